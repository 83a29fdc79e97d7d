// Blend materials: the surfaces along a primary ray behind a blended front one, composited front to back.
// The layers behind are found by the closest-hit order (Scene::closest_hit_after) and shaded per pixel,
// without the prune pass's decisions or proofs: the same bits with pruning on or off.
#include "render/frame_context.hpp"

#include "scene/alpha.hpp"

namespace celbound {

namespace {

// At most this many surfaces along a primary ray are composited (the front one included); the last of them
// counts as opaque.
constexpr int kBlendLayers = 8;

}  // namespace

vec4 FrameContext::blend_behind(const Ray& ray, const SurfacePoint& front, const vec4& front_color, std::uint32_t px,
                                std::uint32_t py, ShadingScratch& scratch, ShadingCounters& counters) const {
    const Material& front_material = scene.material(front.material);
    if (front_material.alpha_mode != AlphaMode::Blend) return front_color;
    const float front_alpha = surface_alpha(front_material, front.uv);
    if (!(front_alpha < 1.0f)) return front_color;
    HitRank after = Scene::kBeforeEveryHit;
    Hit hit;
    scene.closest_hit_after(ray, after, hit, RayKind::Camera);  // the front surface itself
    vec4 sum = front_color * front_alpha;
    float weight = 1.0f - front_alpha;
    for (int layer = 1; layer < kBlendLayers && weight > 0.0f; ++layer) {
        if (!scene.closest_hit_after(ray, after, hit, RayKind::Camera)) {
            sum += background * weight;
            break;
        }
        if (scene.instances()[hit.instance].options.holdout) break;  // holds out what lies behind: (0, 0, 0, 0)
        const SurfacePoint s = scene.surface_at(ray, hit);
        const Material& material = scene.material(s.material);
        scratch.proven.clear();
        const PointShading shading = shade_point(lighting, s, rule_of(s), px, py, pruning, scratch, counters);
        const Highlight highlight =
            material.has_highlights() ? highlight_of(s, material, ray, true, scratch, counters) : Highlight::None;
        const float alpha =
            material.alpha_mode == AlphaMode::Blend && layer + 1 < kBlendLayers ? surface_alpha(material, s.uv) : 1.0f;
        sum += vec4(surface_color(s, material, shading.value, highlight), 1.0f) * (weight * alpha);
        weight *= 1.0f - alpha;
    }
    return sum;
}

}  // namespace celbound
