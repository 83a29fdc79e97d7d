#include "render/stages.hpp"

#include <atomic>
#include <cmath>

namespace celbound {

namespace {

// The colour one primary ray through full-frame position (fx, fy) of pixel (px, py) sees: a hull, the
// background or a surface shaded by the branch and bound (exact in every mode; no node look-up, as the
// prune pass resolved only the leaves the pixel centres see).
vec4 sample_color(const FrameContext& f, float fx, float fy, std::uint32_t px, std::uint32_t py, ShadingScratch& scratch,
                  ShadingCounters& counters) {
    const Ray ray = primary_ray(f.frame, fx, fy);
    scratch.proven.clear();  // a sample's own hit: the proofs of the pixel's hit do not cover it
    Hit hit;
    const bool found = f.scene.closest_hit(ray, hit, Culling::None, RayKind::Camera);
    if (f.hulls) {
        const std::uint32_t h = f.hulls->hull_before(ray, hit);
        if (h != kInvalidIndex) return vec4(f.scene.material(h).hull_color, 1.0f);
    }
    if (!found) return f.background;
    if (f.scene.instances()[hit.instance].options.holdout) return vec4(0.0f);
    const SurfacePoint s = f.scene.surface_at(ray, hit);
    const Material& material = f.scene.material(s.material);
    const BandRule& rule = f.rule_of(s);
    const PointShading shading = shade_point(f.lighting, s, rule, px, py, f.pruning, scratch, counters);
    const Highlight highlight =
        material.has_highlights() ? f.highlight_of(s, material, ray, true, scratch, counters) : Highlight::None;
    return f.blend_behind(ray, s, vec4(f.surface_color(s, material, shading.value, highlight), 1.0f), px, py,
                          scratch, counters);
}

}  // namespace

// Anti-aliasing where it shows: a pixel whose band, object, material, hull or highlight band differs
// from a 4-neighbour's gets `antialias` more samples (an R2 low-discrepancy pattern in the pixel), each
// traced and shaded as sample_color does, and the mean of them and its centre sample. Those images are
// bit-identical with pruning on or off, so are the pixels chosen and their samples.
void antialias_edges(FrameContext& f) {
    const int extra = f.settings.antialias;
    if (extra <= 0) return;
    const auto start = Clock::now();
    auto differs = [&](std::size_t p, std::size_t q) {
        return f.result.band[p] != f.result.band[q] || f.result.object[p] != f.result.object[q] ||
               f.g.material[p] != f.g.material[q] || f.highlights[p] != f.highlights[q] ||
               (!f.hull.empty() && f.hull[p] != f.hull[q]);
    };
    std::atomic<std::uint64_t> edge_pixels{0}, shadow_rays{0}, bounce_rays{0};
    f.pool.parallel_for(
        f.tiles.size(),
        [&](std::size_t i) {
            const Tile& tile = f.tiles[i];
            ShadingCounters counters;
            ShadingScratch scratch;
            std::uint64_t edges = 0;
            for (int y = tile.y0; y < tile.y1; ++y)
                for (int x = tile.x0; x < tile.x1; ++x) {
                    const std::size_t p = static_cast<std::size_t>(y) * f.width + x;
                    const bool edge = (x > 0 && differs(p, p - 1)) || (x + 1 < f.width && differs(p, p + 1)) ||
                                      (y > 0 && differs(p, p - f.width)) || (y + 1 < f.height && differs(p, p + f.width));
                    if (!edge) continue;
                    ++edges;
                    const auto px = static_cast<std::uint32_t>(x + f.x0);
                    const auto py = static_cast<std::uint32_t>(y + f.y0);
                    vec4 sum = f.result.image[p];
                    for (int k = 1; k <= extra; ++k) {
                        const float u = std::fmod(0.5f + 0.7548776662f * static_cast<float>(k), 1.0f);
                        const float v = std::fmod(0.5f + 0.5698402909f * static_cast<float>(k), 1.0f);
                        sum += sample_color(f, static_cast<float>(px) + u, static_cast<float>(py) + v, px, py, scratch,
                                            counters);
                    }
                    f.result.image[p] = sum / static_cast<float>(extra + 1);  // only p reads its colour
                }
            edge_pixels += edges;
            shadow_rays += counters.shadow_rays;
            bounce_rays += counters.bounce_rays;
        },
        stage_poll(f.poll, 0.9, 0.95));
    RenderStats& stats = f.result.stats;
    stats.pixels_antialiased = edge_pixels;
    stats.rays_antialias = edge_pixels * static_cast<std::uint64_t>(extra);
    stats.rays_shadow += shadow_rays;
    stats.rays_bounce += bounce_rays;
    stats.time_antialias = seconds_since(start);
}

}  // namespace celbound
