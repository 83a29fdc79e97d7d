// A material's specular and rim bands: flat colours over the band colour where the view, the normal and
// the lights meet their conditions (material.hpp). Both are decided per pixel from exact per-pixel values
// (a shadow ray only for a light that would give a specular highlight), so pruning cannot change them.
#pragma once

#include "shade/shade.hpp"

#include <cstdint>

namespace celbound {

enum class Highlight : std::uint8_t { None, Rim, Specular };

// The highlight at a surface point of `material` seen along `to_eye` (unit, from the point towards the
// eye). With terms_known, scratch.terms and scratch.visible are the point's as shade_point left them;
// otherwise they are computed here. A specular band wins over a rim band.
Highlight highlight_at(const LightingContext& context, const Material& material, const SurfacePoint& surface,
                       const vec3& to_eye, bool terms_known, ShadingScratch& scratch, ShadingCounters& counters);

}  // namespace celbound
