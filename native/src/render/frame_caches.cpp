#include "celbound/frame_caches.hpp"

#include "indirect/irradiance_cache.hpp"
#include "prune/prune.hpp"
#include "render/gbuffer.hpp"

namespace celbound {

FrameCaches::FrameCaches() : prune_(std::make_unique<PruneCache>()), indirect_(std::make_unique<IrradianceCache>()) {}
FrameCaches::~FrameCaches() = default;

void FrameCaches::evaluate_indirect(std::span<const vec3> positions, std::span<const vec3> normals, std::span<float> out) {
    std::lock_guard lock(indirect_mutex_);
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = indirect_->evaluate(positions[i], normals[i]);
}

GBuffer FrameCaches::take_gbuffer() {
    std::lock_guard lock(gbuffer_mutex_);
    if (!gbuffer_) return GBuffer{};
    GBuffer g = std::move(*gbuffer_);
    gbuffer_.reset();
    return g;
}

void FrameCaches::keep_gbuffer(GBuffer&& g) {
    std::lock_guard lock(gbuffer_mutex_);
    if (!gbuffer_ || gbuffer_->capacity_bytes() < g.capacity_bytes()) gbuffer_ = std::make_unique<GBuffer>(std::move(g));
}

}  // namespace celbound
