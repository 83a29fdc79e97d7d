// The lighting term of the shading model at one surface point (DESIGN.md, "The shading model"):
// L = ambient + (1/π) Σ V·max(0, n·l)·E + L_indirect.
#pragma once

#include "celbound/scene.hpp"

#include <cstdint>

namespace celbound {

struct ShadingOptions {
    bool shadows = true;
    int bounces = 1;
    int bounce_samples = 8;
    std::uint32_t seed = 0;
};

// Ray counts of one pixel's shading.
struct ShadingCounters {
    std::uint64_t shadow_rays = 0;
    std::uint64_t bounce_rays = 0;
};

float ambient_lighting(const World& world);

// (1/π) Σ V·max(0, n·l)·E at a surface point, casting one shadow ray per light that faces it.
float direct_lighting(const Scene& scene, const SurfacePoint& surface, bool shadows, ShadingCounters& counters);

// The one-bounce diffuse estimate: the mean over the samples of albedo · direct lighting at what each
// cosine-distributed ray from the surface hits (a miss adds 0). Deterministic in (seed, pixel).
float indirect_lighting(const Scene& scene, const SurfacePoint& surface, const ShadingOptions& options,
                        std::uint32_t pixel_x, std::uint32_t pixel_y, ShadingCounters& counters);

// The diffuse albedo (luminance) of a material at a texture coordinate.
float albedo(const Material& material, const vec2& uv);

// The origin for a secondary ray leaving a surface: pushed off along the normal by a margin that grows
// with the magnitude of the position, so that the ray does not hit the surface it starts on.
vec3 offset_origin(const SurfacePoint& surface, const vec3& direction);

}  // namespace celbound
