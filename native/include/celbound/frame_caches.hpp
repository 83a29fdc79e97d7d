// What renders of one scene keep from one frame to the next: the prune pass's hierarchies and node
// results, and the irradiance cache. The render call takes them (render.hpp) and they belong to no part
// below it, so that the scene knows nothing of pruning or of the cache. Each is used under its mutex, so
// renders of one scene may run on several threads.
#pragma once

#include "celbound/geometry.hpp"

#include <memory>
#include <mutex>
#include <span>

namespace celbound {

class PruneCache;
class IrradianceCache;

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

private:
    std::unique_ptr<PruneCache> prune_;
    std::mutex prune_mutex_;
    std::unique_ptr<IrradianceCache> indirect_;
    std::mutex indirect_mutex_;
};

}  // namespace celbound
