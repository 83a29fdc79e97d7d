#include "render/stages.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace celbound {

Tile requested_region(const RenderSettings& s) {
    return Tile{s.region_x0, s.region_y0, s.region_x1 < 0 ? s.width : s.region_x1, s.region_y1 < 0 ? s.height : s.region_y1};
}

// The requested region, grown by the reach of the outlines (the widened line radius, one more with soft
// edges, plus the two pixels an edge test reads on either side of its mark: the neighbour, and the pixel
// beyond the pair whose depth tells a surface's slope from a step, outline.cpp's slope_continues) and of
// anti-aliasing (one pixel), so that lines and anti-aliased pixels at the region's border are the full
// frame's.
Tile traced_region(const Scene& scene, const RenderSettings& s) {
    const Tile r = requested_region(s);
    if (!s.outline.enabled && s.antialias == 0) return r;
    int reach = 1;
    if (s.outline.enabled) {
        float widest = outline_width_pixels(s.outline, s.height);
        auto widen = [&](float width) {
            if (width > 0.0f) widest = std::max(widest, std::min(512.0f, line_width_pixels(s.outline, width, s.height)));
        };
        for (const Material& m : scene.materials()) widen(m.outline_width);
        for (const Instance& inst : scene.instances()) widen(inst.options.outline_width);
        const float radius = std::max(0.0f, 0.5f * (widest - 1.0f));
        reach = static_cast<int>(std::ceil(radius)) + 2 + (s.antialias > 0 ? 1 : 0);
    }
    return Tile{std::max(0, r.x0 - reach), std::max(0, r.y0 - reach), std::min(s.width, r.x1 + reach),
                std::min(s.height, r.y1 + reach)};
}

// Cuts the traced region down to the requested one.
void crop_to_region(FrameContext& f) {
    const int rx0 = f.requested.x0;
    const int ry0 = f.requested.y0;
    const int w = f.requested.x1 - rx0;
    const int h = f.requested.y1 - ry0;
    if (w == f.width && h == f.height) return;
    auto crop = [&](auto& v) {
        if (v.empty()) return;
        std::remove_reference_t<decltype(v)> out;
        f.caches.buffers().take(out, static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
        for (int y = 0; y < h; ++y) {
            const auto src = v.begin() + static_cast<std::ptrdiff_t>(y + ry0 - f.y0) * f.width + (rx0 - f.x0);
            std::copy(src, src + w, out.begin() + static_cast<std::ptrdiff_t>(y) * w);
        }
        std::swap(v, out);
        f.caches.buffers().give(std::move(out));
    };
    crop(f.result.image);
    crop(f.result.depth);
    crop(f.result.normal);
    crop(f.result.band);
    crop(f.result.outline);
    crop(f.result.object);
    crop(f.result.prune);
    crop(f.result.lighting);
    f.result.width = w;
    f.result.height = h;
}

}  // namespace celbound
