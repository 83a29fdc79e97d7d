// Direct light at one surface point, before any bound: each light's unshadowed term, the shadow ray that
// tests it, the ambient term and the albedo. Shading (shade/shade.hpp) bounds and bands these values; the
// irradiance cache (indirect/) sums them at its probes' hits, so both see the same light.
#pragma once

#include "celbound/scene.hpp"

#include <cstdint>
#include <vector>

namespace celbound {

// Ray counts of shading.
struct ShadingCounters {
    std::uint64_t shadow_rays = 0;
    std::uint64_t bounce_rays = 0;
    std::uint64_t shadow_rays_skipped = 0;  // shadow tests at the shaded point that the bounds made needless
    std::uint64_t bounce_samples_skipped = 0;
    // Points whose band the prune pass's bound on the cached indirect term decided: no cache look-up.
    std::uint64_t indirect_lookups_saved = 0;
};

// What one light gives a surface point before shadowing: value = max(0, n·l)·E (0 when facing away).
struct LightTerm {
    float value = 0.0f;
    vec3 to_light{0.0f, 0.0f, 1.0f};
    float distance = kInfinity;
};

LightTerm light_term(const Light& light, const SurfacePoint& surface);

// The shadow ray from a surface point towards a light: from the offset origin, stopping short of the light.
Ray shadow_ray(const SurfacePoint& surface, const LightTerm& term);

// Whether nothing blocks the segment from the surface towards the light (one shadow ray).
bool light_visible(const Scene& scene, const SurfacePoint& surface, const LightTerm& term);

// A light's visibility at a point before any shadow ray: 0 when its term adds nothing, 1 when nothing can
// shadow it (shadows off, a light that casts none, a material that receives none), -1 when a ray must tell.
std::int8_t initial_visibility(bool shadows, const Light& light, const Material& material, const LightTerm& term);

float ambient_lighting(const World& world);

// (1/π) Σ V·max(0, n·l)·E at a surface point, casting one shadow ray per light that faces it.
float direct_lighting(const Scene& scene, const SurfacePoint& surface, bool shadows, ShadingCounters& counters);

// direct_lighting with at most `max_shadow_rays` (≥ 1) shadow rays: the same value, bit for bit, where no
// more lights than that need one. Where more do, those lights are sampled in proportion to their unshadowed
// terms by systematic sampling (max_shadow_rays evenly spaced points at offset u ∈ [0, 1) along their
// cumulative sum), each point weighing their total / max_shadow_rays: an unbiased estimate, in which a light
// whose term is at least that weight is sampled every time (many-light sampling, for bounce hits).
// `terms` is scratch.
float sampled_direct_lighting(const Scene& scene, const SurfacePoint& surface, bool shadows, int max_shadow_rays,
                              float u, std::vector<LightTerm>& terms, ShadingCounters& counters);

// The diffuse albedo (luminance, at most 1) of a material at a texture coordinate.
float albedo(const Material& material, const vec2& uv);
// The same at a surface point: times its vertex colour where it has one (clamped to [0, 1], so that
// max_albedo still bounds it).
float albedo(const Material& material, const SurfacePoint& surface);

// An upper bound of albedo over the whole material (its texture's brightest texel).
float max_albedo(const Material& material);

// The origin for a secondary ray leaving a surface: pushed off along the normal by a margin that grows
// with the magnitude of the position, so that the ray does not hit the surface it starts on.
vec3 offset_origin(const SurfacePoint& surface, const vec3& direction);

}  // namespace celbound
