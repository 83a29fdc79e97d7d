// One render call, stage by stage (docs/architecture.md, "A frame, stage by stage"): visibility, the
// indirect cache, the lighting context, the prune pass, shading, anti-aliasing, lines, the crop. Each stage
// is a function of the FrameContext in its own file (render/stages.hpp).
#include "celbound/render.hpp"

#include "celbound/errors.hpp"
#include "celbound/frame_caches.hpp"
#include "indirect/irradiance_cache.hpp"
#include "render/frame_context.hpp"
#include "render/stages.hpp"

#include <mutex>
#include <new>

namespace celbound {

namespace {

// The G-buffer and the scratch buffers go back to the caches for the next frame.
void keep_scratch(FrameContext& f) {
    f.caches.keep_gbuffer(std::move(f.g));
    f.caches.buffers().give(std::move(f.smooth_region));
}

RenderResult run_frame(FrameContext& f) {
    const auto start = Clock::now();
    require_memory(frame_bytes(f.pixels) + f.scene.memory_bytes());
    RenderStats& stats = f.result.stats;
    // The cone-narrowing split shapes the traversal BVH too, so it applies with pruning off as well:
    // "off" and "exact" with the same settings trace the same hierarchy.
    // Held to the end: no render of another cone split rebuilds the BVHs while this one traces them.
    const Scene::HierarchyHold hierarchies(f.scene, f.settings.prune.cone_split ? 1.0f : 0.0f);
    stats.time_build = hierarchies.stats().seconds;
    stats.threads = f.pool.size();
    stats.pruning_suspended = pruning_suspended_reason(f.settings) != nullptr;
    f.frame = make_camera_frame(f.scene.camera(), f.settings.width, f.settings.height);
    f.tiles = make_tiles(f.width, f.height, f.settings.tile_size);
    f.g = f.caches.take_gbuffer();
    f.caches.buffers().take(f.g.depth, f.pixels);  // the last frame's went out with its result
    f.g.resize(f.width, f.height);
    build_hulls(f);

    // The prune pass's state (its hierarchies, in which visibility finds each pixel's leaf) is held for the
    // rest of the render.
    std::unique_lock<std::mutex> prune_lock;
    if (f.pruning) {
        prune_lock = std::unique_lock(f.caches.prune_mutex());
        f.cache = &f.caches.prune();
        prepare_pruning(f);
    }
    trace_visibility(f);
    // The indirect cache is read by shading (and its bounds by the prune pass) for the rest of the render.
    std::unique_lock<std::mutex> indirect_lock;
    if (f.settings.bounces > 0 && f.settings.indirect == IndirectEstimator::Cache) {
        indirect_lock = std::unique_lock(f.caches.indirect_mutex());
        prepare_indirect_cache(f);
    }
    prepare_lighting(f);
    if (f.pruning) run_prune_pass(f);
    shade_pixels(f);
    antialias_edges(f);
    draw_outlines(f);

    f.result.depth = std::move(f.g.depth);
    crop_to_region(f);
    stats.triangles = f.scene.triangle_count();
    stats.triangles_instanced = f.scene.instanced_triangle_count();
    stats.triangles_degenerate = f.scene.degenerate_triangle_count();
    stats.bvh_nodes = f.scene.bvh_node_count();
    stats.memory_hierarchy_bytes = f.cache ? f.cache->memory_bytes() : 0;
    keep_scratch(f);
    stats.memory_bytes = f.scene.memory_bytes() + frame_bytes(f.pixels) + stats.memory_hierarchy_bytes +
                         stats.indirect_memory_bytes;
    stats.time_total = seconds_since(start);
    if (f.poll) f.poll(1.0);  // the work is done: a late cancel keeps the finished image
    return std::move(f.result);
}

// A frame that a cancel (or a callback's error) stopped keeps its passes and scratch for the next frame, as
// a finished frame keeps its scratch: letting a 4K frame's pages go is some 200 ms of unmapping, all of it
// between the cancel and the call's return. (A frame out of memory lets them go.) Keeping them may itself
// fail: then they go.
void keep_buffers(FrameContext& f) noexcept {
    try {
        SpareBuffers& spares = f.caches.buffers();
        RenderResult& r = f.result;
        spares.give(std::move(r.image));
        spares.give(std::move(r.depth));
        spares.give(std::move(r.normal));
        spares.give(std::move(r.band));
        spares.give(std::move(r.outline));
        spares.give(std::move(r.object));
        spares.give(std::move(r.prune));
        spares.give(std::move(r.lighting));
        keep_scratch(f);
    } catch (...) {
    }
}

}  // namespace

const char* pruning_suspended_reason(const RenderSettings& s) {
    if (s.prune.mode == PruningMode::Off) return nullptr;
    if (s.per_light_bands && s.lighting_pass) return "per-light bands and the lighting pass";
    if (s.per_light_bands) return "per-light bands";
    if (s.lighting_pass) return "the lighting pass";
    return nullptr;
}

bool pruning_runs(const RenderSettings& s) {
    return s.prune.mode != PruningMode::Off && pruning_suspended_reason(s) == nullptr;
}

RenderResult render(Scene& scene, const RenderSettings& settings, FrameCaches& caches, const PollFn& poll,
                    const TileProgress& tiles) {
    validate(settings);
    FrameContext frame(scene, settings, caches, poll, tiles);
    try {
        return run_frame(frame);
    } catch (const OutOfMemory&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw;
    } catch (...) {
        keep_buffers(frame);
        throw;
    }
}

RenderResult render(Scene& scene, const RenderSettings& settings, const PollFn& poll, const TileProgress& tiles) {
    FrameCaches caches;
    return render(scene, settings, caches, poll, tiles);
}

}  // namespace celbound
