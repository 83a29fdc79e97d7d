// One render call: settings in, image, passes and statistics out.
#pragma once

#include "celbound/frame_caches.hpp"
#include "celbound/pixel_buffer.hpp"
#include "celbound/poll.hpp"
#include "celbound/scene.hpp"
#include "celbound/settings.hpp"
#include "celbound/tile_progress.hpp"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace celbound {

// Throws InvalidArgument for settings no render can honour (sizes, counts, τ).
void validate(const RenderSettings& settings);

// Why pruning is asked for but does not run with these settings (the lighting pass or per-light bands
// need every pixel's lighting in full), or nullptr when it runs or is off. The one statement of the rule:
// the render, the bindings (celbound.pruning_suspended_reason) and the add-on's passes and panel use it.
const char* pruning_suspended_reason(const RenderSettings& settings);
// Whether a render with these settings runs the prune pass.
bool pruning_runs(const RenderSettings& settings);

struct RenderStats {
    double time_build = 0.0;      // BVHs built this render (meshes and the top level)
    double time_hierarchy = 0.0;  // pruning hierarchies built this render
    double time_visibility = 0.0;
    // visibility = raster: setup and binning (wall) plus the tiles' rasterization (thread time / threads),
    // the triangles set up after frustum culling, and the pixels that traced their ray instead.
    double time_raster = 0.0;
    std::uint64_t raster_triangles = 0;
    std::uint64_t pixels_raster_fallback = 0;
    double time_shading = 0.0;
    double time_outline = 0.0;
    double time_hull = 0.0;            // building this frame's hull shells
    double time_antialias = 0.0;
    // The irradiance cache (indirect = cache with a bounce): its build this render (0 s when reused).
    double time_indirect = 0.0;
    bool indirect_reused = false;
    std::uint64_t indirect_grids = 0;
    std::uint64_t indirect_probes = 0;
    std::uint64_t indirect_probes_invalid = 0;
    std::uint64_t indirect_rays = 0;  // rays its build traced (probe rays and their shadow rays)
    std::uint64_t indirect_memory_bytes = 0;
    std::uint64_t pixels_antialiased = 0;  // edge pixels that got extra samples
    std::uint64_t rays_antialias = 0;      // their extra primary rays
    std::uint64_t hull_triangles = 0;  // their triangles
    double time_total = 0.0;
    std::uint64_t rays_primary = 0;  // primary rays cast (none in culled tiles)
    std::uint64_t tiles_total = 0;
    std::uint64_t tiles_culled = 0;  // tiles whose frustum meets no instance box: no primary rays
    std::uint64_t pixels_culled = 0;  // their pixels (rays_primary + pixels_culled = image pixels)
    std::uint64_t rays_shadow = 0;
    std::uint64_t rays_bounce = 0;
    std::uint64_t shading_invocations = 0;
    std::uint64_t triangles = 0;
    std::uint64_t triangles_instanced = 0;
    std::uint64_t triangles_degenerate = 0;
    std::uint64_t bvh_nodes = 0;
    std::uint64_t memory_bytes = 0;
    std::uint64_t memory_hierarchy_bytes = 0;  // what pruning's hierarchies and node results add
    int threads = 0;
    float tau = 0.0f;  // the τ used (the measured one with tau_auto)
    // Pruning (zero with pruning off).
    double time_prune = 0.0;
    std::uint64_t nodes_total = 0;
    std::uint64_t nodes_visited = 0;
    std::uint64_t nodes_pruned = 0;
    std::uint64_t nodes_evaluated = 0;
    std::uint64_t nodes_reused = 0;
    // Visibility proofs (shaft tests) of the prune pass: node verdicts that a proof decided, per light.
    std::uint64_t nodes_proven_lit = 0;
    std::uint64_t nodes_proven_shadowed = 0;
    std::uint64_t shaft_tests = 0;  // triangle verdicts computed this render (the rest cached)
    double time_shaft = 0.0;
    std::uint64_t pixels_proof_slack = 0;  // pixels of proven nodes shaded in full: too far from the camera's precision
    std::uint64_t pixels_proven_visibility = 0;  // shaded pixels (not pruned) where a proof answered some light's shadow test
    std::uint64_t pixels_shaded = 0;  // pixels that hit geometry
    std::uint64_t pixels_pruned = 0;  // of those, decided by a pruned node
    std::uint64_t pixels_no_rays = 0;
    std::uint64_t pixels_shadow_rays = 0;
    std::uint64_t pixels_bounce_rays = 0;
    std::uint64_t shadow_rays_skipped = 0;
    std::uint64_t bounce_samples_skipped = 0;
    std::uint64_t indirect_lookups_saved = 0;  // shaded pixels whose band the pass's indirect bounds decided: no cache look-up
    std::int64_t paper_pixels_differing = -1;  // paper mode with paper_verify: pixels whose band differs from exact
    std::uint64_t outline_tests_reduced = 0;  // neighbour tests that pruned nodes reduced to the depth test
    bool pruning_suspended = false;  // pruning was asked for, but the lighting pass or per-light bands need every pixel in full
};

// Image and passes, row-major with the top row first.
struct RenderResult {
    int width = 0;
    int height = 0;
    PixelVector<vec4> image;          // linear RGBA
    PixelVector<float> depth;         // +inf on background
    PixelVector<vec3> normal;         // world shading normal, 0 on background
    PixelVector<std::int32_t> band;   // -1 on background
    PixelVector<float> outline;       // 1 where a line is drawn (with antialias: its coverage)
    PixelVector<std::int32_t> object; // -1 on background
    // With pruning: 0 pruned node, 1 no rays, 2 shadow rays, 3 bounce rays, 4 no rays because visibility
    // proofs answered its shadow tests; -1 background.
    PixelVector<std::int32_t> prune;
    PixelVector<float> lighting;      // with lighting_pass: the lighting value L before banding, 0 on background
    RenderStats stats;
};

// Renders the scene's camera view. `caches` keeps what later renders of the same scene reuse (prune
// hierarchies and node results, the irradiance cache). `poll` (optional) is called on the calling thread
// with the fraction done and returns false to cancel, which throws Cancelled. `tiles` (optional) receives
// each tile of the result once, on the calling thread, as its shading finishes (tile_progress.hpp): a
// render that completes has handed over every tile before it returns; a cancel during shading hands over
// the finished ones before Cancelled is thrown. Handing tiles out changes nothing in the result.
RenderResult render(Scene& scene, const RenderSettings& settings, FrameCaches& caches, const PollFn& poll = {},
                    const TileProgress& tiles = {});

// The same with caches of its own: nothing is kept for the next call.
RenderResult render(Scene& scene, const RenderSettings& settings, const PollFn& poll = {},
                    const TileProgress& tiles = {});

}  // namespace celbound
