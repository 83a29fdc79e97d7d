// The lighting term of the shading model at one surface point (docs/pruning.md, "The pipeline"):
// L = ambient + (1/π) Σ V·max(0, n·l)·E + L_indirect, and its branch-and-bound evaluation, which casts a
// shadow or bounce ray only while the band of L is still undecided and always gives the band that the
// full evaluation gives (the float expressions are the same, and every partial bound is monotone).
#pragma once

#include "celbound/scene.hpp"
#include "celbound/settings.hpp"
#include "lighting/direct_light.hpp"
#include "shade/toon.hpp"

#include <cstdint>
#include <vector>

namespace celbound {

class IrradianceCache;

struct ShadingOptions {
    bool shadows = true;
    int bounces = 1;
    int bounce_samples = 8;  // the path estimator's rays per point
    IndirectEstimator indirect = IndirectEstimator::Cache;
    std::uint32_t seed = 0;
    // Each light banded on its own (ambient + that light + indirect) and the bands' values summed, so that
    // bands stack where lights overlap; evaluated in full (no branch and bound).
    bool per_light_bands = false;
};

// Everything per render that shading a point needs.
struct LightingContext {
    const Scene* scene = nullptr;
    ShadingOptions options;
    float ambient = 0.0f;
    // An upper bound of one bounce sample's float value albedo·L_direct anywhere in the scene (may be ∞).
    double sample_bound = kInfinity;
    // The cache the indirect term reads: set exactly when there is a bounce and the estimator is Cache.
    const IrradianceCache* cache = nullptr;
};

// Whether the indirect term is the path estimator's per-pixel rays (a bounce, Path, samples > 0).
bool traces_bounces(const ShadingOptions& options);

// The cached indirect term at a surface point (0 without a cache).
float cached_indirect(const LightingContext& context, const SurfacePoint& surface);

// The bound above, from the lights' largest irradiance at the geometry and the largest albedo.
double bounce_sample_bound(const Scene& scene);

// An upper bound of the float value of the path estimator's whole estimate (all samples at sample_bound);
// 0 when no bounce rays are traced.
float indirect_upper_bound(const LightingContext& context);

// How a point's band was found, for the prune pass image: 1 without rays, 2 after shadow rays, 3 after
// bounce rays. (0 is a pixel of a pruned node, decided without shading.)
enum class ShadingPath : std::uint8_t { Pruned = 0, NoRays = 1, ShadowRays = 2, BounceRays = 3 };

// One bounce sample under branch and bound: where it landed and the interval of its value a·L_direct.
struct BounceSample {
    SurfacePoint point{};
    float albedo = 0.0f;
    float lo = 0.0f;
    float hi = 0.0f;
    std::uint32_t unknown = 0;  // lights at the point whose visibility is not tested yet
};

// Per-thread buffers of shade_point, reused between calls.
struct ShadingScratch {
    std::vector<LightTerm> terms;
    std::vector<std::int8_t> visible;  // per light: 1 lit, 0 shadowed or facing away, -1 untested
    std::vector<BounceSample> samples;
    std::vector<LightTerm> sample_terms;  // samples × lights
    std::vector<std::int8_t> sample_visible;
    // Per light, what visibility proofs know at the point to shade (1 lit, 0 shadowed, -1 unknown), set by
    // the caller before shading it; empty: nothing. point_terms takes it where a shadow ray would be cast.
    std::vector<std::int8_t> proven;
    std::uint32_t proofs_applied = 0;  // point_terms: lights whose shadow test `proven` answered
    std::vector<std::uint32_t> ray_order;  // shade_point: the lights whose rays it may cast, in its order
};

struct PointShading {
    std::int32_t band = 0;
    float value = 0.0f;     // the position between shade and lit colour (tone_value of the lighting)
    float lighting = kNaN;  // the lighting value L where it was evaluated in full (NaN where the bounds decided)
    ShadingPath path = ShadingPath::NoRays;
};

// Every light's exact n·l at the point (scratch.terms) and its visibility before any ray (scratch.visible:
// 1 lit, 0 facing away, -1 a shadow ray must tell).
void point_terms(const LightingContext& context, const SurfacePoint& surface, ShadingScratch& scratch);

// The answer of a shadow ray at the shaded point traced before shade_point runs (the renderer traces the
// first shadow rays of neighbouring pixels together, as one packet): light `light` is visible or not.
// shade_point takes it where it would cast that ray, and counts the ray there as cast.
struct KnownVisibility {
    std::uint32_t light = kInvalidIndex;
    bool visible = false;
    float indirect = kNaN;  // the cached indirect term at the point, where first_shadow_light evaluated it
    // Bounds on the cached indirect term at the point (the prune pass's, LeafDecision::indirect_lo and
    // indirect_hi; +inf: none). The branch and bound tries them before it looks the cache up.
    float indirect_lo = 0.0f;
    float indirect_hi = kInfinity;
    // scratch already holds point_terms' result for the point (terms, visible, proofs_applied, with the
    // same scratch.proven): shade_point does not compute it again.
    bool terms = false;
};

// The light whose shadow ray shade_point (with the same arguments and `known`'s bounds on the indirect
// term) casts first at this point, or kInvalidIndex when it casts none. Leaves scratch.terms as
// shade_point computes them, and known.indirect the cached indirect term where it evaluated it (NaN
// elsewhere), for shade_point to take.
std::uint32_t first_shadow_light(const LightingContext& context, const SurfacePoint& surface, const BandRule& rule,
                                 bool branch_and_bound, ShadingScratch& scratch, KnownVisibility& known);

// The band and tone value of the point under `rule`. With branch_and_bound false this is the plain full
// evaluation (every shadow and bounce ray); with it true, rays stop as soon as the band is decided and the
// point lies off the soft ramps of its band's edges. Both give the same band and value. Afterwards
// scratch.terms and scratch.visible hold the point's light terms and what is known of their visibility.
PointShading shade_point(const LightingContext& context, const SurfacePoint& surface, const BandRule& rule,
                         std::uint32_t pixel_x, std::uint32_t pixel_y, bool branch_and_bound,
                         ShadingScratch& scratch, ShadingCounters& counters, const KnownVisibility& known = {});

}  // namespace celbound
