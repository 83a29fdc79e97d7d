#include "render/stages.hpp"

#include "indirect/irradiance_cache.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace celbound {

namespace {

// Weber's law: a just-noticeable difference of 4% of the mean lighting of the visible surfaces (ambient
// plus unshadowed direct light, no rays), as τ.
float weber_tau(const Scene& scene, const GBuffer& g, float ambient) {
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t p = 0; p < g.pixels(); ++p) {
        if (g.instance[p] == kInvalidIndex) continue;
        double direct = 0.0;
        for (const Light& light : scene.lights()) direct += light_term(light, g.surface[p]).value;
        sum += ambient + direct / kPi;
        ++n;
    }
    const double mean = n ? sum / static_cast<double>(n) : 0.0;
    const double tau = 0.04 * mean;
    return tau > 1e-6 ? static_cast<float>(tau) : 1e-6f;
}

// Everything that node results depend on, except the camera: a changed signature drops them.
std::string prune_signature(const Scene& scene, const RenderSettings& s, float tau, std::uint64_t indirect_version) {
    std::string sig;
    sig.reserve(128);  // past the small-string buffer from the start (the fields below are some 70 bytes)
    auto put = [&sig](const auto& v) { sig.append(reinterpret_cast<const char*>(&v), sizeof(v)); };
    put(scene.content_version());
    put(s.prune.mode);
    put(s.prune.hierarchy.kind);
    put(s.prune.hierarchy.octree_max_depth);
    put(s.prune.hierarchy.octree_min_primitives);
    put(s.prune.hierarchy.cells);
    put(s.prune.cone_split);
    put(s.shadows);
    put(s.bounces);
    put(s.bounce_samples);
    put(s.prove_visibility);
    put(s.indirect);
    put(s.indirect_resolution);
    put(s.indirect_rays);
    put(indirect_version);
    put(s.quantizer);
    put(s.bands);
    put(tau);
    return sig;
}

// The largest max-norm of a primary ray origin over the traced region: origins are affine in the pixel
// position for every camera, so a convex norm peaks at a corner.
float primary_origin_magnitude(const FrameContext& f) {
    float m = 0.0f;
    for (const float x : {static_cast<float>(f.x0), static_cast<float>(f.x0 + f.width)})
        for (const float y : {static_cast<float>(f.y0), static_cast<float>(f.y0 + f.height)}) {
            const vec3 o = primary_ray(f.frame, x, y).origin;
            m = std::max({m, std::abs(o.x), std::abs(o.y), std::abs(o.z)});
        }
    return m * (1.0f + 1e-5f);
}

}  // namespace

// The scene's irradiance cache, built for this content or kept from an earlier render.
void prepare_indirect_cache(FrameContext& f) {
    IrradianceCache& cache = f.caches.indirect();
    const IrradianceCacheOptions options{f.settings.shadows, f.settings.indirect_resolution, f.settings.indirect_rays};
    const IrradianceCacheStats& cs = cache.prepare(f.scene, options, f.pool, stage_poll(f.poll, 0.15, 0.2));
    RenderStats& stats = f.result.stats;
    stats.time_indirect = cs.seconds;
    stats.indirect_reused = cs.reused;
    stats.indirect_grids = cs.grids;
    stats.indirect_probes = cs.probes;
    stats.indirect_probes_invalid = cs.probes_invalid;
    stats.indirect_rays = cs.reused ? 0 : cs.rays;
    stats.indirect_memory_bytes = cs.memory_bytes;
    if (!cache.empty()) f.lighting.cache = &cache;
}

// What shading needs once per frame: the lighting context, τ and the band rule of every material.
void prepare_lighting(FrameContext& f) {
    f.lighting.scene = &f.scene;
    f.lighting.options = ShadingOptions{f.settings.shadows,  f.settings.bounces, f.settings.bounce_samples,
                                       f.settings.indirect, f.settings.seed,    f.settings.per_light_bands};
    f.lighting.ambient = ambient_lighting(f.scene.world());
    f.tint = light_tint(f.scene);
    f.lighting.sample_bound = f.pruning && traces_bounces(f.lighting.options) ? bounce_sample_bound(f.scene) : kInfinity;
    f.tau = f.settings.tau_auto ? weber_tau(f.scene, f.g, f.lighting.ambient) : f.settings.tau;
    f.result.stats.tau = f.tau;
    for (const Material& m : f.scene.materials())
        f.rules.push_back(band_rule(m, f.settings.quantizer, f.settings.bands, f.tau));
    f.default_rule = band_rule(default_material(), f.settings.quantizer, f.settings.bands, f.tau);
}

// Before visibility: the hierarchies (visibility finds each pixel's leaf in them) and the largest primary
// ray origin.
void prepare_pruning(FrameContext& f) {
    f.result.stats.time_hierarchy = f.cache->prepare_hierarchies(f.scene, f.settings.prune, &f.pool);
    f.origin_max = primary_origin_magnitude(f);
}

void run_prune_pass(FrameContext& f) {
    const auto start = Clock::now();
    RenderStats& stats = f.result.stats;
    PruneInputs inputs;
    inputs.lighting = &f.lighting;
    inputs.rules = &f.rules;
    inputs.default_rule = &f.default_rule;
    inputs.indirect_hi = indirect_upper_bound(f.lighting);
    inputs.tau = f.tau;
    inputs.prove_visibility = f.settings.prove_visibility;
    inputs.signature = prune_signature(f.scene, f.settings, f.tau, f.caches.indirect().version());
    const PruneStats ps = f.cache->run(f.scene, f.settings.prune, inputs, f.g.instance, f.g.leaf, f.g.back_facing,
                                      &f.pool, stage_poll(f.poll, 0.2, 0.2));
    stats.time_prune = seconds_since(start);
    stats.nodes_total = ps.nodes_total;
    stats.nodes_visited = ps.nodes_visited;
    stats.nodes_pruned = ps.nodes_pruned;
    stats.nodes_evaluated = ps.nodes_evaluated;
    stats.nodes_reused = ps.nodes_reused;
    stats.nodes_proven_lit = ps.nodes_proven_lit;
    stats.nodes_proven_shadowed = ps.nodes_proven_shadowed;
    stats.shaft_tests = ps.shaft_tests;
    stats.time_shaft = ps.shaft_seconds;
    f.caches.buffers().take(f.result.prune, f.pixels);  // shading writes every pixel
}

}  // namespace celbound
