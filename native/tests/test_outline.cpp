// Outlines from G-buffer inputs: silhouettes, object, depth and normal edges, and widening.
#include "lines/outline.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

namespace celbound {
namespace {

struct Buffers {
    int w, h;
    std::vector<float> depth;
    std::vector<vec3> normal;
    std::vector<std::int32_t> object;
    std::vector<std::uint32_t> material;
    Buffers(int width, int height)
        : w(width), h(height), depth(static_cast<std::size_t>(width * height), kInfinity),
          normal(static_cast<std::size_t>(width * height), vec3(0.0f)),
          object(static_cast<std::size_t>(width * height), -1),
          material(static_cast<std::size_t>(width * height), kInvalidIndex) {}
    std::size_t at(int x, int y) const { return static_cast<std::size_t>(y * w + x); }
    void fill(int x0, int y0, int x1, int y1, std::int32_t obj, float d, const vec3& n = vec3(0, 0, 1),
              std::uint32_t mat = 0) {
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                object[at(x, y)] = obj;
                depth[at(x, y)] = d;
                normal[at(x, y)] = n;
                material[at(x, y)] = mat;
            }
    }
    EdgeInputs inputs(std::span<const LineStyle> styles = {}) const {
        return {w, h, depth, normal, object, material, styles, {}, {}};
    }
    std::vector<std::uint8_t> marks(const OutlineSettings& s) const {
        std::vector<std::uint8_t> m(static_cast<std::size_t>(w * h), 7);
        mark_edges(inputs(), s, 0, h, m);
        return m;
    }
};

std::string picture(const std::vector<std::uint8_t>& m, int w, int h) {
    std::string s;
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) s += m[static_cast<std::size_t>(y * w + x)] ? '#' : '.';
        s += '\n';
    }
    return s;
}

TEST(MarkEdges, SilhouetteRingOnTheObjectSide) {
    Buffers b(8, 8);
    b.fill(2, 2, 6, 6, 1, 3.0f);
    const auto m = b.marks(OutlineSettings{});
    EXPECT_EQ(picture(m, 8, 8),
              "........\n"
              "........\n"
              "..####..\n"
              "..#..#..\n"
              "..#..#..\n"
              "..####..\n"
              "........\n"
              "........\n");
}

TEST(MarkEdges, NearerObjectCarriesTheLineAndTiesGoLeftOrUp) {
    Buffers b(6, 3);
    b.fill(0, 0, 3, 3, 1, 2.0f);
    b.fill(3, 0, 6, 3, 2, 5.0f);  // farther
    OutlineSettings s;
    EXPECT_EQ(picture(b.marks(s), 6, 3), "..#...\n..#...\n..#...\n");
    b.fill(3, 0, 6, 3, 2, 1.0f);  // nearer now
    EXPECT_EQ(picture(b.marks(s), 6, 3), "...#..\n...#..\n...#..\n");
    b.fill(3, 0, 6, 3, 2, 2.0f);  // a tie: the left pixel
    EXPECT_EQ(picture(b.marks(s), 6, 3), "..#...\n..#...\n..#...\n");
    s.object = false;
    s.material = false;
    EXPECT_EQ(picture(b.marks(s), 6, 3), "......\n......\n......\n");
}

TEST(MarkEdges, DepthAndNormalThresholds) {
    OutlineSettings s;
    s.object = false;
    s.material = false;
    Buffers b(4, 1);
    b.fill(0, 0, 2, 1, 1, 1.0f);
    b.fill(2, 0, 4, 1, 1, 1.01f);  // 1 % apart: under the 5 % threshold
    EXPECT_EQ(picture(b.marks(s), 4, 1), "....\n");
    b.fill(2, 0, 4, 1, 1, 1.2f);
    EXPECT_EQ(picture(b.marks(s), 4, 1), ".#..\n");
    s.depth = false;
    EXPECT_EQ(picture(b.marks(s), 4, 1), "....\n");
    b.fill(2, 0, 4, 1, 1, 1.0f, glm::normalize(vec3(1, 0, 1)));  // 45°: under 60°
    EXPECT_EQ(picture(b.marks(s), 4, 1), "....\n");
    b.fill(2, 0, 4, 1, 1, 1.0f, vec3(1, 0, 0));  // 90°
    EXPECT_EQ(picture(b.marks(s), 4, 1), ".#..\n");
    s.normal = false;
    EXPECT_EQ(picture(b.marks(s), 4, 1), "....\n");
}

// A floor seen at a grazing angle by a perspective camera: its depth grows by far more than the threshold
// from one row to the next towards the horizon, but its inverse steps evenly, so no line lies on it; the
// box standing on it keeps its lines, and the same depths under an orthographic projection (where they
// are not a plane) do draw lines.
TEST(MarkEdges, NoDepthLinesAlongAPlaneSeenAtAGrazingAngle) {
    const int w = 12, h = 16;
    Buffers b(w, h);
    for (int y = 0; y < h; ++y) b.fill(0, y, w, y + 1, 1, 1.0f / (0.02f + 0.05f * static_cast<float>(y)));
    ASSERT_GT(b.depth[b.at(0, 0)], 1.5f * b.depth[b.at(0, 1)]);  // 60% apart: far over the threshold
    OutlineSettings s;
    s.normal = false;
    const auto floor_only = b.marks(s);
    EXPECT_EQ(std::count(floor_only.begin(), floor_only.end(), 1), 0) << picture(floor_only, w, h);
    b.fill(4, 6, 8, 10, 2, 2.0f);  // a box in front
    const auto m = b.marks(s);
    EXPECT_TRUE(m[b.at(4, 6)] && m[b.at(7, 9)] && m[b.at(4, 8)]);
    EXPECT_FALSE(m[b.at(1, 2)] || m[b.at(10, 13)]);
    Buffers ortho = b;
    EdgeInputs in = ortho.inputs();
    in.affine_depth = true;
    std::vector<std::uint8_t> lines(static_cast<std::size_t>(w * h), 0);
    mark_edges(in, s, 0, h, lines);
    EXPECT_TRUE(lines[b.at(1, 1)] && lines[b.at(1, 2)]);  // the steepest rows step unevenly in depth (the nearer marked)
}

TEST(MarkEdges, RowRangesAgreeWithTheWholeImage) {
    Buffers b(9, 9);
    b.fill(1, 1, 7, 5, 1, 2.0f);
    b.fill(3, 3, 8, 8, 2, 1.5f, vec3(0, 1, 0), 3);
    const auto whole = b.marks(OutlineSettings{});
    std::vector<std::uint8_t> parts(81, 9);
    for (int y0 = 0; y0 < 9; y0 += 2) mark_edges(b.inputs(), OutlineSettings{}, y0, std::min(9, y0 + 2), parts);
    EXPECT_EQ(whole, parts);
}

// The rule mark_edges follows, pixel by pixel: a pixel is marked when an edge lies between it and one of
// its four neighbours and it is the nearer (the one that hits, at a silhouette); depth ties go to the left
// or top pixel. Written out independently of mark_edges' one-test-per-pair walk.
std::vector<std::uint8_t> four_neighbour_marks(const EdgeInputs& in, const OutlineSettings& s) {
    const float cos_angle = std::cos(s.normal_angle);
    std::vector<std::uint8_t> m(static_cast<std::size_t>(in.width * in.height), 0);
    for (int y = 0; y < in.height; ++y)
        for (int x = 0; x < in.width; ++x) {
            const std::size_t p = static_cast<std::size_t>(y * in.width + x);
            const int dxs[4] = {1, -1, 0, 0}, dys[4] = {0, 0, 1, -1};
            for (int k = 0; k < 4; ++k) {
                const int nx = x + dxs[k], ny = y + dys[k];
                if (nx < 0 || ny < 0 || nx >= in.width || ny >= in.height) continue;
                const std::size_t q = static_cast<std::size_t>(ny * in.width + nx);
                const bool hp = in.object[p] >= 0, hq = in.object[q] >= 0;
                if (!hp && !hq) continue;
                bool edge, mine;
                if (hp != hq) {
                    edge = s.silhouette;
                    mine = hp;
                } else {
                    const float dp = in.depth[p], dq = in.depth[q];
                    // The step continues a surface's slope when the pixel beyond p (beyond q), on p's (q's)
                    // object, extrapolates the affine quantity through p (q) to within the threshold of q (p).
                    auto affine = [&](float d) { return in.affine_depth ? d : 1.0f / d; };
                    auto extrapolates = [&](int fx, int fy, std::size_t from, std::size_t to) {
                        if (fx < 0 || fy < 0 || fx >= in.width || fy >= in.height) return false;
                        const std::size_t far = static_cast<std::size_t>(fy * in.width + fx);
                        if (in.object[far] != in.object[from]) return false;
                        const float want = affine(in.depth[to]);
                        return std::abs(want - (2.0f * affine(in.depth[from]) - affine(in.depth[far]))) <=
                               s.depth_threshold * std::abs(want);
                    };
                    const bool on_slope = extrapolates(x - dxs[k], y - dys[k], p, q) ||
                                          extrapolates(nx + dxs[k], ny + dys[k], q, p);
                    const bool depth_edge =
                        s.depth && std::abs(dp - dq) > s.depth_threshold * std::min(dp, dq) && !on_slope;
                    const bool smooth = !in.smooth_region.empty() && in.smooth_region[p] != 0 &&
                                        in.smooth_region[p] == in.smooth_region[q];
                    edge = smooth ? depth_edge
                                  : (s.object && in.object[p] != in.object[q]) ||
                                        (s.material && in.material[p] != in.material[q]) || depth_edge ||
                                        (s.normal && glm::dot(in.normal[p], in.normal[q]) < cos_angle);
                    mine = std::abs(dp - dq) <= 0x1p-17f * std::min(dp, dq) ? (k == 0 || k == 2) : dp <= dq;
                }
                if (edge && mine) m[p] = 1;
            }
        }
    return m;
}

TEST(MarkEdges, EachPairTestedOnceMarksWhatTheFourNeighbourRuleMarks) {
    std::mt19937 rng(5);
    for (int trial = 0; trial < 60; ++trial) {
        Buffers b(23, 37);
        std::vector<std::uint64_t> smooth(b.depth.size(), 0);
        // Overlapping random rectangles of objects, materials, depths (some equal: ties) and normals.
        for (int r = 0; r < 12; ++r) {
            const int x0 = static_cast<int>(rng() % 23), y0 = static_cast<int>(rng() % 37);
            const int x1 = std::min(23, x0 + 1 + static_cast<int>(rng() % 9));
            const int y1 = std::min(37, y0 + 1 + static_cast<int>(rng() % 9));
            const float d = 1.0f + static_cast<float>(rng() % 4);
            const vec3 n = glm::normalize(vec3(static_cast<float>(rng() % 3), 1.0f, static_cast<float>(rng() % 2)));
            b.fill(x0, y0, x1, y1, static_cast<std::int32_t>(rng() % 3), d, n, static_cast<std::uint32_t>(rng() % 2));
            if (r % 3 == 0) {  // a slope: steep planes in depth (or in its inverse), steps of 6–30% a pixel
                const float gx = 0.06f * static_cast<float>(rng() % 6), gy = 0.06f * static_cast<float>(rng() % 6);
                for (int y = y0; y < y1; ++y)
                    for (int x = x0; x < x1; ++x) {
                        const float v = 1.0f + gx * static_cast<float>(x - x0) + gy * static_cast<float>(y - y0);
                        b.depth[b.at(x, y)] = trial % 5 < 2 ? d * v : d / v;
                    }
            }
            for (int y = y0; y < y1; ++y)
                for (int x = x0; x < x1; ++x) smooth[b.at(x, y)] = rng() % 4 ? r + 1 : 0;
        }
        OutlineSettings s;
        s.depth = trial % 2 == 0;
        s.material = trial % 3 != 0;
        EdgeInputs in = b.inputs();
        if (trial % 4 < 2) in.smooth_region = smooth;
        in.affine_depth = trial % 5 < 2 || trial % 7 == 0;
        // Row ranges of random heights, as the stage's jobs split the image.
        std::vector<std::uint8_t> marks(b.depth.size(), 7);
        for (int y0 = 0; y0 < 37;) {
            const int y1 = std::min(37, y0 + 1 + static_cast<int>(rng() % 6));
            mark_edges(in, s, y0, y1, marks);
            y0 = y1;
        }
        ASSERT_EQ(marks, four_neighbour_marks(in, s)) << "trial " << trial;
    }
}

TEST(WidenEdges, DisksOfTheLineWidth) {
    const int w = 7, h = 7;
    Buffers b(w, h);
    std::vector<std::uint8_t> marks(49, 0);
    marks[3 * 7 + 3] = 1;
    std::vector<float> out(49, -1.0f);
    std::vector<std::uint32_t> line_material(49, 0);
    auto widen = [&](float width) {
        widen_edges(marks, b.inputs(), OutlineSettings{}, width, 0, h, out, line_material);
        std::vector<std::uint8_t> m(49);
        for (std::size_t i = 0; i < 49; ++i) m[i] = out[i] != 0.0f;
        for (float v : out) EXPECT_TRUE(v == 0.0f || v == 1.0f);
        return picture(m, w, h);
    };
    EXPECT_EQ(widen(1.0f), ".......\n.......\n.......\n...#...\n.......\n.......\n.......\n");
    EXPECT_EQ(widen(3.0f), ".......\n.......\n...#...\n..###..\n...#...\n.......\n.......\n");
    EXPECT_EQ(widen(5.0f), ".......\n...#...\n..###..\n.#####.\n..###..\n...#...\n.......\n");
    EXPECT_FLOAT_EQ(outline_width_pixels(OutlineSettings{.width = 0.01f, .width_relative = true}, 480), 4.8f);
    EXPECT_EQ(outline_width_pixels(OutlineSettings{.width = 3.0f}, 480), 3.0f);
}

TEST(LineStyles, PerMaterialWidthColourAndOnOff) {
    // Two squares of materials 0 and 1: material 1 draws 3-pixel lines, material 0 none at all.
    Buffers b(12, 6);
    b.fill(1, 1, 5, 5, 1, 2.0f, vec3(0, 0, 1), 0);
    b.fill(7, 1, 11, 5, 2, 2.0f, vec3(0, 0, 1), 1);
    const std::vector<LineStyle> styles{{false, 1.0f, vec3(1, 0, 0)}, {true, 3.0f, vec3(0, 1, 0)}, {true, 1.0f, vec3(0)}};
    std::vector<std::uint8_t> marks(72, 0);
    mark_edges(b.inputs(styles), OutlineSettings{}, 0, 6, marks);
    for (int y = 0; y < 6; ++y)
        for (int x = 0; x < 6; ++x) EXPECT_EQ(marks[b.at(x, y)], 0) << x << "," << y;  // material 0: off
    EXPECT_EQ(marks[b.at(7, 1)], 1);
    std::vector<float> out(72, 0.0f);
    std::vector<std::uint32_t> line_material(72, 0);
    widen_edges(marks, b.inputs(styles), OutlineSettings{}, 1.0f, 0, 6, out, line_material);
    EXPECT_EQ(out[b.at(6, 2)], 1.0f);  // widened one pixel outwards from x = 7
    EXPECT_EQ(line_material[b.at(6, 2)], 1u);
    EXPECT_EQ(out[b.at(5, 2)], 0.0f);
    EXPECT_EQ(line_material[b.at(5, 2)], kInvalidIndex);
}

}  // namespace
}  // namespace celbound
