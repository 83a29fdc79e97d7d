#include "lines/outline.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace celbound {

float line_width_pixels(const OutlineSettings& settings, float width, int image_height) {
    if (settings.width_relative) return width * static_cast<float>(image_height);
    if (settings.reference_height > 0)
        return width * (static_cast<float>(image_height) / static_cast<float>(settings.reference_height));
    return width;
}

float falloff_scale(const OutlineSettings& s, float depth) {
    if (!(s.falloff_end > s.falloff_start) || !(depth > s.falloff_start)) return 1.0f;
    if (depth >= s.falloff_end) return s.falloff_min;
    const float f = (depth - s.falloff_start) / (s.falloff_end - s.falloff_start);
    return 1.0f + (s.falloff_min - 1.0f) * f;
}

namespace {

// Two neighbours' depths that only float rounding tells apart: along a row of a plane seen level (a floor
// under a camera without roll) every pixel lies at one depth, and the rounding of each hit's position
// would put a material edge's line on either side at random, a ±1 px wobble along a straight edge. A
// surface's real depth step between neighbours is far larger (2⁻¹⁷ ≈ 7.6e-6 is some 64 ulps).
bool depths_tie(float a, float b) { return std::abs(a - b) <= 0x1p-17f * std::min(a, b); }

constexpr std::size_t kNoPixel = static_cast<std::size_t>(-1);

// What is affine in the pixel position over a plane: the depth under an orthographic projection, its
// inverse under a perspective one.
float planar(const EdgeInputs& in, float depth) { return in.affine_depth ? depth : 1.0f / depth; }

// Whether the depth step from pixel a to its neighbour b continues a surface's own slope: the pixel before
// a (after b) along the same line, on a's (b's) object, extrapolates through a (b) to within the depth
// threshold of b (a). A plane seen at a grazing angle steps far in depth from one pixel to the next, but
// evenly: no edge lies on it. kNoPixel: no such pixel (the image's border).
bool slope_continues(const EdgeInputs& in, const OutlineSettings& s, std::size_t a, std::size_t b,
                     std::size_t before_a, std::size_t after_b) {
    auto continues = [&](std::size_t far, std::size_t from, std::size_t to) {
        if (far == kNoPixel || in.object[far] != in.object[from]) return false;
        const float q = planar(in, in.depth[to]);
        const float predicted = 2.0f * planar(in, in.depth[from]) - planar(in, in.depth[far]);
        return std::abs(q - predicted) <= s.depth_threshold * std::abs(q);
    };
    return continues(before_a, a, b) || continues(after_b, b, a);
}

// Whether an edge lies between pixel a and its right or lower neighbour b (before_a and after_b: the pixels
// beyond them on that line, or kNoPixel); when it does, `a_marked` and `b_marked` say which of them carries
// the line: at a silhouette the one that hits, else the nearer (both at equal depths), and on a depth tie
// a, the left or top pixel (normal, material or object edges on one surface).
bool edge_between(const EdgeInputs& in, const OutlineSettings& s, float cos_angle, std::size_t a, std::size_t b,
                  std::size_t before_a, std::size_t after_b, bool& a_marked, bool& b_marked, std::uint64_t& reduced) {
    const bool hit_a = in.object[a] >= 0;
    const bool hit_b = in.object[b] >= 0;
    if (!hit_a && !hit_b) return false;
    if (hit_a != hit_b) {  // silhouette against the background, on the object's side
        a_marked = hit_a;
        b_marked = hit_b;
        return s.silhouette;
    }
    const float da = in.depth[a];
    const float db = in.depth[b];
    const bool tie = depths_tie(da, db);
    a_marked = tie || da <= db;
    b_marked = !tie && db <= da;
    const bool depth_edge = s.depth && std::abs(da - db) > s.depth_threshold * std::min(da, db) &&
                            !slope_continues(in, s, a, b, before_a, after_b);
    if (!in.smooth_region.empty() && in.smooth_region[a] != 0 && in.smooth_region[a] == in.smooth_region[b]) {
        ++reduced;  // one pruned node, one material, a narrow cone: only a depth edge is possible
        return depth_edge;
    }
    if (s.object && in.object[a] != in.object[b]) return true;
    if (s.material && in.material[a] != in.material[b]) return true;
    if (depth_edge) return true;
    if (s.normal && glm::dot(in.normal[a], in.normal[b]) < cos_angle) return true;
    return false;
}

}  // namespace

std::uint64_t mark_edges(const EdgeInputs& in, const OutlineSettings& s, int row_begin, int row_end,
                         std::span<std::uint8_t> marks) {
    std::uint64_t reduced = 0;
    const float cos_angle = std::cos(s.normal_angle);
    const int w = in.width;
    const int h = in.height;
    const auto at = [w](int x, int y) { return static_cast<std::size_t>(y) * w + x; };
    for (int y = row_begin; y < row_end; ++y)
        std::fill_n(marks.begin() + static_cast<std::ptrdiff_t>(at(0, y)), w, std::uint8_t{0});
    // Each edge between a pixel and its right or lower neighbour is tested once and marks the pixels that
    // edge_between picks. A lower neighbour on the next job's first row, and an upper one on the previous
    // job's last, are tested by both jobs, each marking only its own rows: no job writes another's.
    auto test = [&](std::size_t p, std::size_t q, std::size_t before_p, std::size_t after_q, bool mark_p, bool mark_q) {
        bool p_marked = false, q_marked = false;
        if (!edge_between(in, s, cos_angle, p, q, before_p, after_q, p_marked, q_marked, reduced)) return;
        if (p_marked && mark_p) marks[p] = 1;
        if (q_marked && mark_q) marks[q] = 1;
    };
    for (int y = row_begin; y < row_end; ++y) {
        for (int x = 0; x < w; ++x) {
            const std::size_t p = at(x, y);
            if (x + 1 < w) test(p, at(x + 1, y), x > 0 ? at(x - 1, y) : kNoPixel, x + 2 < w ? at(x + 2, y) : kNoPixel, true, true);
            if (y + 1 < h)
                test(p, at(x, y + 1), y > 0 ? at(x, y - 1) : kNoPixel, y + 2 < h ? at(x, y + 2) : kNoPixel, true,
                     y + 1 < row_end);
            if (y == row_begin && y > 0)
                test(at(x, y - 1), p, y > 1 ? at(x, y - 2) : kNoPixel, y + 1 < h ? at(x, y + 1) : kNoPixel, false, true);
        }
    }
    for (int y = row_begin; y < row_end; ++y)
        for (int x = 0; x < w; ++x) {
            const std::size_t p = at(x, y);
            if (!marks[p]) continue;
            const LineStyle* style = style_of(in, style_index(in, p));
            if (style && !style->enabled) marks[p] = 0;
        }
    return reduced;
}

void widen_edges(std::span<const std::uint8_t> marks, const EdgeInputs& in, const OutlineSettings& settings,
                 float line_width, int row_begin, int row_end, std::span<float> outline,
                 std::span<std::uint32_t> line_style, bool coverage) {
    // Hard: a disk of radius (width - 1) / 2 about each marked pixel's centre (width 1 or less keeps the
    // mark as it is). Coverage: a disk of radius width / 2, each pixel covered by R + 1/2 − distance (so
    // width 1 still keeps just the mark), the most covering mark winning.
    auto radius = [coverage](float width) { return coverage ? 0.5f * width : std::max(0.0f, 0.5f * (width - 1.0f)); };
    float widest = radius(line_width);
    for (const LineStyle& st : in.styles) widest = std::max(widest, radius(st.width));
    const int reach = static_cast<int>(std::ceil(coverage ? widest + 0.5f : widest));
    const int width = in.width;
    const int height = in.height;
    // Most pixels have no mark within `reach` of them, and no line: near[y][x] says whether row y has a mark
    // within `reach` columns of x (a running count over the row), window[x] whether the rows within `reach`
    // of the row being widened do, and only those pixels scan their square.
    // (With reach 0 the square is the pixel itself: its mark says it.)
    const bool screened = reach > 0;
    const int top = std::max(0, row_begin - reach), bottom = std::min(height, row_end + reach);
    std::vector<std::uint8_t> near, window;
    if (screened) {
        near.resize(static_cast<std::size_t>(std::max(0, bottom - top)) * width);
        window.resize(width);
    }
    for (int y = top; screened && y < bottom; ++y) {
        const std::uint8_t* row = marks.data() + static_cast<std::size_t>(y) * width;
        std::uint8_t* out = near.data() + static_cast<std::size_t>(y - top) * width;
        int count = 0;  // marks in columns [x − reach, x + reach]
        for (int x = 0; x < std::min(reach, width); ++x) count += row[x];
        for (int x = 0; x < width; ++x) {
            if (x + reach < width) count += row[x + reach];
            out[x] = count != 0 ? 1 : 0;
            if (x - reach >= 0) count -= row[x - reach];
        }
    }
    for (int y = row_begin; y < row_end; ++y) {
        std::fill(window.begin(), window.end(), std::uint8_t{0});
        for (int ny = std::max(top, y - reach); screened && ny < std::min(bottom, y + reach + 1); ++ny) {
            const std::uint8_t* row = near.data() + static_cast<std::size_t>(ny - top) * width;
            for (int x = 0; x < width; ++x) window[x] |= row[x];
        }
        for (int x = 0; x < width; ++x) {
            const std::size_t p = static_cast<std::size_t>(y) * width + x;
            if (!(screened ? window[x] : marks[p])) {
                outline[p] = 0.0f;
                line_style[p] = kInvalidIndex;
                continue;
            }
            std::uint32_t covering = kInvalidIndex;
            float best = 0.0f;
            for (int dy = -reach; dy <= reach && best < 1.0f; ++dy) {
                const int ny = y + dy;
                if (ny < 0 || ny >= height) continue;
                for (int dx = -reach; dx <= reach; ++dx) {
                    const int nx = x + dx;
                    if (nx < 0 || nx >= width) continue;
                    const std::size_t q = static_cast<std::size_t>(ny) * width + nx;
                    if (!marks[q]) continue;
                    const std::uint32_t index = style_index(in, q);
                    const LineStyle* style = style_of(in, index);
                    const float r = radius((style ? style->width : line_width) * falloff_scale(settings, in.depth[q]));
                    const float d2 = static_cast<float>(dx * dx + dy * dy);
                    float c;
                    if (coverage) {
                        c = std::clamp(r + 0.5f - std::sqrt(d2), 0.0f, 1.0f);
                    } else {
                        c = d2 > r * r + 1e-3f ? 0.0f : 1.0f;
                    }
                    if (c <= best) continue;
                    best = c;
                    covering = index;
                    if (best >= 1.0f) break;
                }
            }
            outline[p] = best;
            line_style[p] = covering;
        }
    }
}

}  // namespace celbound
