// VisibilityRaster::rasterize_tile: the z-test of one tile's binned screen triangles, four pixel centres
// per SIMD vector. Each pixel's result depends only on its centre and the set of candidates (evaluated
// directly there, never stepped incrementally from a tile corner), so tiles of any size agree.
#include "raster/visibility_raster.hpp"

#include "base/simd_lanes.hpp"

#include <algorithm>

namespace celbound::raster {

namespace {

static_assert(__STDCPP_DEFAULT_NEW_ALIGNMENT__ >= 16, "SIMD loads need 16-byte aligned vectors");

// The tie rule: equal keys go to the lower instance, then the lower triangle.
bool before(const RasterSource& a, const RasterSource& b) {
    return a.instance != b.instance ? a.instance < b.instance : a.triangle < b.triangle;
}

template <class V>
void rasterize(const ScreenTriangle& t, const PixelRect& tile, const std::vector<RasterSource>& sources,
               TileSamples& out) {
    static_assert(V::width == 4);
    using F = typename V::F;
    const int xs = std::max(t.x0, tile.x0), xe = std::min(t.x1, tile.x1);
    const int ys = std::max(t.y0, tile.y0), ye = std::min(t.y1, tile.y1);
    if (xs >= xe || ys >= ye) return;
    const F inf = V::splat(kInfinity), zero = V::splat(0.0f);
    const F lo_edge = V::splat(-kEdgeSlack), hi_edge = V::splat(kEdgeSlack);
    const F first = V::splat(static_cast<float>(xs)), last = V::splat(static_cast<float>(xe));
    alignas(16) const float offsets[4] = {0.5f, 1.5f, 2.5f, 3.5f};
    const F lane = V::load(offsets);
    F a[3], b[3], c[3];
    for (int i = 0; i < 3; ++i) a[i] = V::splat(t.a[i]), b[i] = V::splat(t.b[i]), c[i] = V::splat(t.c[i]);
    const F ka = V::splat(t.ka), kb = V::splat(t.kb), kc = V::splat(t.kc);
    const F kmin = V::splat(t.key_min), kmax = V::splat(t.key_max), slack = V::splat(t.slack);
    const F unsure_lo = V::splat(t.key_min - t.slack);
    const int x_begin = tile.x0 + ((xs - tile.x0) & ~3);  // whole vectors of the row
    for (int y = ys; y < ye; ++y) {
        const F py = V::splat(static_cast<float>(y) + 0.5f);
        const std::size_t row = static_cast<std::size_t>(y - tile.y0) * static_cast<std::size_t>(out.stride);
        for (int x = x_begin; x < xe; x += 4) {
            const std::size_t base = row + static_cast<std::size_t>(x - tile.x0);
            const F px = V::add(V::splat(static_cast<float>(x)), lane);  // x + k + 0.5, exact
            const auto valid = V::both(V::gt(px, first), V::lt(px, last));
            if (t.unsure) {
                V::store(&out.other_lo[base],
                         V::std_min(V::load(&out.other_lo[base]), V::select(valid, unsure_lo, inf)));
                continue;
            }
            F e[3];
            for (int i = 0; i < 3; ++i) e[i] = V::add(V::add(V::mul(a[i], px), V::mul(b[i], py)), c[i]);
            const F m = V::std_min(V::std_min(e[0], e[1]), e[2]);
            const auto near = V::both(valid, V::gt(m, lo_edge));
            if (V::bits(near) == 0) continue;
            auto covered = near;
            for (int i = 0; i < 3; ++i)
                covered = V::both(covered, (t.top_left >> i & 1u) ? V::le(zero, e[i]) : V::lt(zero, e[i]));
            const auto unsure = V::both(near, V::le(m, hi_edge));
            const F key = V::std_min(V::std_max(V::add(V::add(V::mul(ka, px), V::mul(kb, py)), kc), kmin), kmax);
            const F lo = V::sub(key, slack), hi = V::add(key, slack);
            const F best = V::load(&out.key[base]), best_lo = V::load(&out.lo[base]), best_hi = V::load(&out.hi[base]);
            const auto better = V::both(covered, V::lt(key, best));
            const auto tie = V::both(covered, V::eq(key, best));
            // Every candidate but the winner leaves its lower key bound in other_lo.
            F other = V::load(&out.other_lo[base]);
            other = V::std_min(other, V::select(covered, V::select(better, best_lo, lo), inf));
            other = V::std_min(other, V::select(unsure, lo, inf));
            V::store(&out.other_lo[base], other);
            V::store(&out.key[base], V::select(better, key, best));
            V::store(&out.lo[base], V::select(better, lo, best_lo));
            V::store(&out.hi[base], V::select(better, hi, best_hi));
            const unsigned won = V::bits(better), tied = V::bits(tie);
            for (unsigned k = 0; k < 4; ++k) {
                std::uint32_t& owner = out.owner[base + k];
                if (won >> k & 1u) owner = t.owner;
                else if ((tied >> k & 1u) && owner != t.owner && before(sources[t.owner], sources[owner])) {
                    // An exact tie (the pixel is not sure either way): the rule picks the owner.
                    owner = t.owner;
                    alignas(16) float l[4], h[4];
                    V::store(l, lo);
                    V::store(h, hi);
                    out.lo[base + k] = l[k];
                    out.hi[base + k] = h[k];
                }
            }
        }
    }
}

}  // namespace

void VisibilityRaster::rasterize_tile(const PixelRect& tile, TileSamples& out) const {
    out.rect = tile;
    const int w = tile.x1 - tile.x0, h = tile.y1 - tile.y0;
    out.stride = (w + 3) & ~3;
    const std::size_t n = static_cast<std::size_t>(out.stride) * static_cast<std::size_t>(h);
    out.owner.assign(n, kInvalidIndex);
    out.sure.assign(n, 0);
    out.key.assign(n, kInfinity);
    out.lo.assign(n, kInfinity);
    out.hi.assign(n, kInfinity);
    out.other_lo.assign(n, kInfinity);
    const std::size_t bin = bin_of(tile);
    for (std::uint32_t i = bin_start_[bin]; i < bin_start_[bin + 1]; ++i) {
#if defined(CELBOUND_LANES_SSE2)
        rasterize<lanes::Sse2>(bin_items_[i], tile, sources_, out);
#else
        rasterize<lanes::Portable>(bin_items_[i], tile, sources_, out);
#endif
    }
    // Sure: nothing else within the winner's key interval, no edge near the centre, clear of the clip planes.
    for (std::size_t p = 0; p < n; ++p) {
        const bool sure = out.owner[p] == kInvalidIndex
                              ? out.other_lo[p] == kInfinity
                              : out.other_lo[p] > out.hi[p] && out.lo[p] > near_key_ && out.hi[p] < far_key_;
        out.sure[p] = sure ? 1 : 0;
    }
}

}  // namespace celbound::raster
