#include "celbound/frame_caches.hpp"

#include "indirect/irradiance_cache.hpp"
#include "prune/prune.hpp"

namespace celbound {

FrameCaches::FrameCaches() : prune_(std::make_unique<PruneCache>()), indirect_(std::make_unique<IrradianceCache>()) {}
FrameCaches::~FrameCaches() = default;

void FrameCaches::evaluate_indirect(std::span<const vec3> positions, std::span<const vec3> normals, std::span<float> out) {
    std::lock_guard lock(indirect_mutex_);
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = indirect_->evaluate(positions[i], normals[i]);
}

}  // namespace celbound
