// What renders of one scene keep from one frame to the next: the prune pass's hierarchies and node
// results, the irradiance cache, the last G-buffer and spare per-pixel buffers. The render call takes
// them (render.hpp) and they belong to no part below it, so that the scene knows nothing of pruning or of
// the cache. Each is used under its mutex, so renders of one scene may run on several threads.
#pragma once

#include "celbound/geometry.hpp"
#include "celbound/spare_buffers.hpp"

#include <memory>
#include <mutex>
#include <span>

namespace celbound {

class PruneCache;
class IrradianceCache;
struct GBuffer;

class FrameCaches {
public:
    FrameCaches();
    ~FrameCaches();
    FrameCaches(const FrameCaches&) = delete;
    FrameCaches& operator=(const FrameCaches&) = delete;

    PruneCache& prune() { return *prune_; }
    std::mutex& prune_mutex() { return prune_mutex_; }
    IrradianceCache& indirect() { return *indirect_; }
    const IrradianceCache& indirect() const { return *indirect_; }
    std::mutex& indirect_mutex() { return indirect_mutex_; }

    // The cached one-bounce indirect term at world positions with shading normals, as the last render with
    // the cache built it (0 before one); takes the cache's mutex.
    void evaluate_indirect(std::span<const vec3> positions, std::span<const vec3> normals, std::span<float> out);

    // The G-buffer a render of this scene left (its pages stay mapped for the next: a 1080p one is some
    // 160 MB, which faulting in again costs every frame), or an empty one; a render takes it and keeps its
    // own here when it finishes. Renders on several threads at once each get one.
    GBuffer take_gbuffer();
    void keep_gbuffer(GBuffer&& g);

    // Spare pass and scratch buffers (spare_buffers.hpp). Shared: a result's passes may be handed back
    // after the caches are gone (then they are simply freed).
    SpareBuffers& buffers() { return *buffers_; }
    std::weak_ptr<SpareBuffers> buffers_handle() const { return buffers_; }

private:
    std::unique_ptr<PruneCache> prune_;
    std::mutex prune_mutex_;
    std::unique_ptr<IrradianceCache> indirect_;
    std::mutex indirect_mutex_;
    std::unique_ptr<GBuffer> gbuffer_;
    std::mutex gbuffer_mutex_;
    std::shared_ptr<SpareBuffers> buffers_ = std::make_shared<SpareBuffers>();
};

}  // namespace celbound
