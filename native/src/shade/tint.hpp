// Coloured light: the tint that light and world colour give a band's colour, while the band itself is
// decided from the scalar lighting L (luminance) alone.
//
// The rule (docs/guide.md, "Coloured light"): the shade colour is multiplied by the world's chromaticity
// (its colour over its luminance), the lit colour by the chromaticity of ambient_rgb + Σ_i rgb_i · term_i
// with term_i each light's *unshadowed* term at the point (light_term, no visibility), and the band value
// mixes the two as before. It uses no rays, so a pruned pixel gets exactly the tint the full evaluation
// gives: pruning `exact` stays bit-identical to `off`.
#pragma once

#include "celbound/scene.hpp"
#include "lighting/direct_light.hpp"

#include <span>

namespace celbound {

struct LightTint {
    enum class Kind { White, Constant, PerPoint };
    Kind kind = Kind::White;  // White: every colour is grey, tints are exactly 1 (the luminance-only image)
    vec3 world{1.0f};         // the shade colour's tint
    vec3 constant{1.0f};      // Constant: the lit tint when every light and the world share a chromaticity
};

// The colour over its luminance; white for a colour of no luminance.
vec3 chromaticity(const vec3& rgb);

LightTint light_tint(const Scene& scene);

// The lit colour's tint at a shaded point. `terms`, where given, are every light's light_term at that point
// as the shading computed them (point_terms), so that they are not computed again; the same value either way.
vec3 lit_tint(const LightTint& tint, const Scene& scene, const SurfacePoint& surface, std::span<const LightTerm> terms = {});

}  // namespace celbound
