// Longer than 400 lines: one test suite of the BVH, sharing its structural checker.
// The BVH builder's structural invariants, its wide view and walks (accel/).
#include "celbound/bvh.hpp"
#include "celbound/errors.hpp"
#include "celbound/mesh.hpp"
#include "celbound/scene.hpp"
#include "geometry/triangle.hpp"

#include "accel/wide_traversal.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace celbound {
namespace {

using test::random_in_box;
using test::random_unit;

bool box_inside(const Bounds3& inner, const Bounds3& outer) {
    return outer.lo.x <= inner.lo.x && outer.lo.y <= inner.lo.y && outer.lo.z <= inner.lo.z &&
           inner.hi.x <= outer.hi.x && inner.hi.y <= outer.hi.y && inner.hi.z <= outer.hi.z;
}

bool same_box(const Bounds3& a, const Bounds3& b) { return a.lo == b.lo && a.hi == b.hi; }

struct BvhShape {
    std::size_t leaves = 0;
    int max_depth = 0;
    std::uint32_t max_leaf = 0;
};

// Checks every structural invariant of a BVH over `boxes` and returns its shape.
BvhShape check_bvh(const Bvh& bvh, const std::vector<Bounds3>& boxes, const BvhBuildOptions& options = {}) {
    BvhShape shape;
    const std::size_t n = boxes.size();
    if (n == 0) {
        EXPECT_TRUE(bvh.nodes.empty());
        EXPECT_TRUE(bvh.primitives.empty());
        return shape;
    }
    EXPECT_FALSE(bvh.nodes.empty());
    EXPECT_LE(bvh.nodes.size(), 2 * n - 1) << "node count exceeds 2n - 1";
    // Every primitive exactly once.
    EXPECT_EQ(bvh.primitives.size(), n);
    std::vector<int> seen(n, 0);
    for (std::uint32_t p : bvh.primitives) {
        EXPECT_LT(p, n);
        if (p < n) ++seen[p];
    }
    for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(seen[i], 1) << "primitive " << i;
    if (::testing::Test::HasFailure()) return shape;

    Bounds3 all;
    for (const Bounds3& b : boxes) grow(all, b);
    EXPECT_TRUE(same_box(bvh.nodes[0].box, all)) << "the root box is not the union of all primitive boxes";

    // Walk the tree: every node reached exactly once, every primitive slot covered by exactly one leaf.
    std::vector<int> node_visits(bvh.nodes.size(), 0);
    std::vector<int> slot_cover(n, 0);
    struct Item {
        std::uint32_t index;
        int depth;
    };
    std::vector<Item> stack{{0u, 0}};
    while (!stack.empty()) {
        const Item item = stack.back();
        stack.pop_back();
        if (item.index >= bvh.nodes.size()) {
            ADD_FAILURE() << "node index " << item.index << " out of range";
            return shape;
        }
        if (++node_visits[item.index] > 1) {
            ADD_FAILURE() << "node " << item.index << " reached twice";
            return shape;
        }
        const BvhNode& node = bvh.nodes[item.index];
        shape.max_depth = std::max(shape.max_depth, item.depth);
        EXPECT_FALSE(is_empty(node.box)) << "node " << item.index;
        if (node.is_leaf()) {
            ++shape.leaves;
            shape.max_leaf = std::max(shape.max_leaf, node.count);
            EXPECT_LE(static_cast<std::size_t>(node.first) + node.count, n) << "leaf " << item.index;
            if (static_cast<std::size_t>(node.first) + node.count > n) return shape;
            Bounds3 tight;
            for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
                ++slot_cover[k];
                const Bounds3& pb = boxes[bvh.primitives[k]];
                EXPECT_TRUE(box_inside(pb, node.box)) << "primitive " << bvh.primitives[k] << " outside leaf";
                grow(tight, pb);
            }
            EXPECT_TRUE(same_box(tight, node.box)) << "leaf " << item.index << " box is not tight";
            if (node.count > options.max_leaf_size) {
                EXPECT_EQ(item.depth, kMaxBvhDepth)
                    << "leaf of " << node.count << " primitives above the depth limit (max_leaf_size "
                    << options.max_leaf_size << ")";
            }
        } else {
            EXPECT_LT(static_cast<std::size_t>(node.first) + 1, bvh.nodes.size());
            EXPECT_GT(node.first, item.index) << "children must follow their parent";
            if (node.first + 1 >= bvh.nodes.size() || node.first <= item.index) return shape;
            const BvhNode& l = bvh.nodes[node.first];
            const BvhNode& r = bvh.nodes[node.first + 1];
            EXPECT_TRUE(box_inside(l.box, node.box)) << "left child outside node " << item.index;
            EXPECT_TRUE(box_inside(r.box, node.box)) << "right child outside node " << item.index;
            Bounds3 both = l.box;
            grow(both, r.box);
            EXPECT_TRUE(same_box(both, node.box)) << "node " << item.index << " box is not its children's union";
            stack.push_back({node.first, item.depth + 1});
            stack.push_back({node.first + 1, item.depth + 1});
        }
    }
    for (std::size_t i = 0; i < node_visits.size(); ++i) EXPECT_EQ(node_visits[i], 1) << "unreachable node " << i;
    for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(slot_cover[k], 1) << "primitive slot " << k;
    EXPECT_LE(shape.max_depth, kMaxBvhDepth);
    return shape;
}

std::vector<Bounds3> triangle_boxes(const MeshData& d) {
    std::vector<Bounds3> boxes;
    for (const uvec3& t : d.triangles) {
        Bounds3 b;
        grow(b, d.positions[t.x]);
        grow(b, d.positions[t.y]);
        grow(b, d.positions[t.z]);
        boxes.push_back(b);
    }
    return boxes;
}

Bounds3 box_at(const vec3& lo, const vec3& hi) { return Bounds3{lo, hi}; }

// ---------------------------------------------------------------------------------------------------------
// Builder invariants

TEST(BvhBuild, ZeroPrimitives) {
    const std::vector<Bounds3> boxes;
    const Bvh bvh = build_bvh(boxes);
    EXPECT_TRUE(bvh.nodes.empty());
    EXPECT_TRUE(bvh.primitives.empty());
    EXPECT_TRUE(bvh.wide.empty());
    int visits = 0;
    traverse_wide(bvh, vec3(0.0f), safe_reciprocal(vec3(0, 0, -1)), 0.0f, kInfinity, kInfinity,
                  [&](std::uint32_t, const BvhNode&, float) {
                      ++visits;
                      return false;
                  });
    EXPECT_EQ(visits, 0);
}

TEST(BvhBuild, SinglePrimitive) {
    const std::vector<Bounds3> boxes{box_at(vec3(-1, -2, -3), vec3(1, 2, 3))};
    const Bvh bvh = build_bvh(boxes);
    ASSERT_EQ(bvh.nodes.size(), 1u);
    EXPECT_TRUE(bvh.nodes[0].is_leaf());
    EXPECT_EQ(bvh.nodes[0].first, 0u);
    EXPECT_EQ(bvh.nodes[0].count, 1u);
    check_bvh(bvh, boxes);
}

TEST(BvhBuild, RandomSoups) {
    std::mt19937 rng(1234);
    for (std::size_t n : {2u, 3u, 7u, 8u, 9u, 100u, 1000u, 5000u}) {
        SCOPED_TRACE("n = " + std::to_string(n));
        const MeshData soup = test::random_soup(rng, n, -10.0f, 10.0f, 1.0f);
        const std::vector<Bounds3> boxes = triangle_boxes(soup);
        const BvhShape shape = check_bvh(build_bvh(boxes), boxes);
        if (n > 8) {
            EXPECT_GT(shape.leaves, 1u);
        }
    }
}

TEST(BvhBuild, LargeTreesBuiltOnTwoThreadsAreValidAndReproducible) {
    // Above 65536 primitives the two halves of the root build in parallel and are merged.
    std::mt19937 rng(4321);
    const MeshData soup = test::random_soup(rng, 150000, -50.0f, 50.0f, 0.5f);
    const std::vector<Bounds3> boxes = triangle_boxes(soup);
    const Bvh a = build_bvh(boxes);
    check_bvh(a, boxes);
    const Bvh b = build_bvh(boxes);
    ASSERT_EQ(a.nodes.size(), b.nodes.size());
    EXPECT_EQ(a.primitives, b.primitives);
    for (std::size_t i = 0; i < a.nodes.size(); ++i) {
        EXPECT_EQ(a.nodes[i].first, b.nodes[i].first);
        EXPECT_EQ(a.nodes[i].count, b.nodes[i].count);
    }
}

TEST(BvhBuild, RandomSoupsWithOtherOptions) {
    std::mt19937 rng(99);
    const MeshData soup = test::random_soup(rng, 2000, -5.0f, 5.0f, 2.0f);
    const std::vector<Bounds3> boxes = triangle_boxes(soup);
    for (const BvhBuildOptions& options :
         {BvhBuildOptions{.bin_count = 2}, BvhBuildOptions{.bin_count = 64},
          BvhBuildOptions{.max_leaf_size = 1}, BvhBuildOptions{.max_leaf_size = 2, .traversal_cost = 0.1f},
          BvhBuildOptions{.max_leaf_size = 32, .traversal_cost = 8.0f}}) {
        SCOPED_TRACE("bins " + std::to_string(options.bin_count) + " leaf " + std::to_string(options.max_leaf_size));
        check_bvh(build_bvh(boxes, options), boxes, options);
    }
}

TEST(BvhBuild, Grid) {
    const MeshData g = test::grid(64, 0.25f, -8.0f);
    const std::vector<Bounds3> boxes = triangle_boxes(g);  // flat boxes: zero extent in z
    const BvhShape shape = check_bvh(build_bvh(boxes), boxes);
    EXPECT_GT(shape.leaves, boxes.size() / 8);
}

TEST(BvhBuild, CoincidentCentroids) {
    // Identical boxes: no split separates them, so the builder must split by order to bound the leaves.
    std::vector<Bounds3> same(1000, box_at(vec3(0.0f), vec3(1.0f)));
    BvhShape shape = check_bvh(build_bvh(same), same);
    EXPECT_LE(shape.max_leaf, BvhBuildOptions{}.max_leaf_size);

    // Boxes of many sizes about one centre.
    std::vector<Bounds3> nested;
    for (int i = 1; i <= 777; ++i) nested.push_back(box_at(vec3(-0.01f * i), vec3(0.01f * i)));
    shape = check_bvh(build_bvh(nested), nested);
    EXPECT_LE(shape.max_leaf, BvhBuildOptions{}.max_leaf_size);

    // Two clusters of coincident centroids, and a leaf size of one.
    std::vector<Bounds3> two;
    for (int i = 0; i < 300; ++i) two.push_back(box_at(vec3(i % 2 ? 5.0f : -5.0f), vec3(i % 2 ? 6.0f : -4.0f)));
    const BvhBuildOptions one{.max_leaf_size = 1};
    shape = check_bvh(build_bvh(two, one), two, one);
    EXPECT_EQ(shape.max_leaf, 1u);
}

TEST(BvhBuild, DepthStaysWithinTheLimit) {
    // Exponentially spaced boxes make SAH peel off a few primitives per level: a deep, list-like tree.
    std::vector<Bounds3> boxes;
    float x = 1.0f;
    for (int i = 0; i < 200; ++i, x *= 1.5f) boxes.push_back(box_at(vec3(x, 0, 0), vec3(1.25f * x, 1, 1)));
    for (std::uint32_t leaf : {1u, 8u}) {
        const BvhBuildOptions options{.max_leaf_size = leaf};
        const BvhShape shape = check_bvh(build_bvh(boxes, options), boxes, options);
        EXPECT_LE(shape.max_depth, kMaxBvhDepth);
    }
    // With two bins, each level of boxes at 2^-124 .. 2^126 splits off only the largest: a chain of ~250
    // levels unless the builder stops at the depth limit (the traversal stack holds 64 entries).
    std::vector<Bounds3> chain;
    for (int i = 0; i <= 250; ++i) {
        const float lo = std::ldexp(1.0f, i - 124);
        chain.push_back(box_at(vec3(lo, 0, 0), vec3(1.25f * lo, 1, 1)));
    }
    const BvhBuildOptions two_bins{.bin_count = 2, .max_leaf_size = 1};
    const Bvh deep = build_bvh(chain, two_bins);
    const BvhShape shape = check_bvh(deep, chain, two_bins);
    EXPECT_EQ(shape.max_depth, kMaxBvhDepth);
    // Traversal at the full depth still visits every leaf whose box the ray meets (the stack holds 64).
    const vec3 o(0.0f, 0.5f, 0.5f), d(1.0f, 0.0f, 0.0f);
    const vec3 inv = safe_reciprocal(d);
    std::vector<int> visited(deep.nodes.size(), 0);
    traverse_wide(deep, o, inv, 0.0f, kInfinity, kInfinity, [&](std::uint32_t index, const BvhNode&, float) {
        ++visited[index];
        return false;
    });
    std::size_t met = 0;
    for (std::size_t i = 0; i < deep.nodes.size(); ++i) {
        if (!deep.nodes[i].is_leaf()) continue;
        const bool meets = intersect_box(deep.nodes[i].box, o, inv, 0.0f, kInfinity) != kInfinity;
        met += meets;
        EXPECT_EQ(visited[i], meets ? 1 : 0) << "leaf " << i;
    }
    EXPECT_GT(met, 150u);
}

TEST(BvhBuild, RejectsBadInput) {
    std::vector<Bounds3> boxes{box_at(vec3(0.0f), vec3(1.0f))};
    EXPECT_THROW(build_bvh(boxes, BvhBuildOptions{.bin_count = 1}), InvalidArgument);
    EXPECT_THROW(build_bvh(boxes, BvhBuildOptions{.bin_count = 65}), InvalidArgument);
    EXPECT_THROW(build_bvh(boxes, BvhBuildOptions{.max_leaf_size = 0}), InvalidArgument);
    boxes.push_back(Bounds3{});  // empty
    EXPECT_THROW(build_bvh(boxes), InvalidArgument);
    boxes.back() = box_at(vec3(0.0f), vec3(1.0f, std::numeric_limits<float>::quiet_NaN(), 1.0f));
    EXPECT_THROW(build_bvh(boxes), InvalidArgument);
    boxes.back() = box_at(vec3(0.0f), vec3(1.0f, kInfinity, 1.0f));
    EXPECT_THROW(build_bvh(boxes), InvalidArgument);
}

TEST(BvhTraversal, VisitsEveryLeafTheRayMeets) {
    // A leaf whose box the ray crosses must be visited (no callback stops the traversal early).
    std::mt19937 rng(7);
    const MeshData soup = test::random_soup(rng, 500, -4.0f, 4.0f, 0.5f);
    const std::vector<Bounds3> boxes = triangle_boxes(soup);
    const Bvh bvh = build_bvh(boxes);
    for (int r = 0; r < 2000; ++r) {
        const vec3 o = random_in_box(rng, vec3(-6.0f), vec3(6.0f));
        const vec3 d = random_unit(rng);
        std::vector<int> visited(bvh.nodes.size(), 0);
        const vec3 inv = safe_reciprocal(d);
        traverse_wide(bvh, o, inv, 0.0f, kInfinity, kInfinity, [&](std::uint32_t index, const BvhNode&, float) {
            ++visited[index];
            return false;
        });
        for (std::size_t i = 0; i < bvh.nodes.size(); ++i) {
            if (!bvh.nodes[i].is_leaf()) {
                EXPECT_EQ(visited[i], 0);
                continue;
            }
            // An independent slab test in double.
            const Bounds3& b = bvh.nodes[i].box;
            double enter = 0.0, exit = std::numeric_limits<double>::infinity();
            for (int a = 0; a < 3; ++a) {
                double t0 = (static_cast<double>(b.lo[a]) - o[a]) * inv[a];
                double t1 = (static_cast<double>(b.hi[a]) - o[a]) * inv[a];
                if (t0 > t1) std::swap(t0, t1);
                enter = std::max(enter, t0);
                exit = std::min(exit, t1);
            }
            const double margin = 1e-6 * std::max(1.0, std::abs(exit));
            if (enter < exit - margin) {
                EXPECT_EQ(visited[i], 1) << "leaf " << i << " skipped, ray " << r;
            }
            if (enter > exit + margin) {
                EXPECT_EQ(visited[i], 0) << "leaf " << i << " visited though missed";
            }
            EXPECT_LE(visited[i], 1);
        }
        if (::testing::Test::HasFailure()) return;
    }
}

// The wide view holds every binary leaf exactly once, with the binary nodes' own boxes, each wide node
// 1 to 4 children, and every binary node below a wide child inside that child's box.
void check_wide(const Bvh& bvh) {
    if (bvh.nodes.empty()) {
        EXPECT_TRUE(bvh.wide.empty());
        return;
    }
    ASSERT_FALSE(bvh.wide.empty());
    std::vector<int> leaf_seen(bvh.nodes.size(), 0), wide_seen(bvh.wide.size(), 0);
    std::vector<std::uint32_t> stack{0};
    wide_seen[0] = 1;
    while (!stack.empty()) {
        const WideNode& w = bvh.wide[stack.back()];
        stack.pop_back();
        ASSERT_GE(w.count, 1u);
        ASSERT_LE(w.count, 4u);
        for (std::uint32_t i = 0; i < w.count; ++i) {
            Bounds3 box;
            for (int a = 0; a < 3; ++a) {
                box.lo[a] = w.lo[a][i];
                box.hi[a] = w.hi[a][i];
            }
            if (w.child[i] & kWideLeaf) {
                const std::uint32_t leaf = w.child[i] & ~kWideLeaf;
                ASSERT_LT(leaf, bvh.nodes.size());
                EXPECT_TRUE(bvh.nodes[leaf].is_leaf());
                EXPECT_TRUE(same_box(box, bvh.nodes[leaf].box));
                ++leaf_seen[leaf];
            } else {
                ASSERT_LT(w.child[i], bvh.wide.size());
                ++wide_seen[w.child[i]];
                stack.push_back(w.child[i]);
                const WideNode& c = bvh.wide[w.child[i]];
                for (std::uint32_t j = 0; j < c.count; ++j) {
                    Bounds3 inner;
                    for (int a = 0; a < 3; ++a) {
                        inner.lo[a] = c.lo[a][j];
                        inner.hi[a] = c.hi[a][j];
                    }
                    EXPECT_TRUE(box_inside(inner, box));
                }
            }
        }
    }
    for (std::size_t i = 0; i < bvh.nodes.size(); ++i) EXPECT_EQ(leaf_seen[i], bvh.nodes[i].is_leaf() ? 1 : 0) << i;
    for (std::size_t i = 0; i < bvh.wide.size(); ++i) EXPECT_EQ(wide_seen[i], 1) << "wide node " << i;
}

TEST(BvhWide, HoldsEveryLeafOnce) {
    std::mt19937 rng(11);
    for (const std::size_t n : {1u, 2u, 3u, 5u, 17u, 500u, 4000u}) {
        std::vector<Bounds3> boxes;
        for (std::size_t i = 0; i < n; ++i) {
            const vec3 c = random_in_box(rng, vec3(-10.0f), vec3(10.0f));
            boxes.push_back(box_at(c, c + random_in_box(rng, vec3(0.01f), vec3(2.0f))));
        }
        for (const std::uint32_t leaf : {1u, 4u, 8u}) check_wide(build_bvh(boxes, BvhBuildOptions{.max_leaf_size = leaf}));
    }
}

TEST(BvhWide, WalkGivesIntersectBoxEntries) {
    // The walk with an infinite bound meets every leaf the ray meets, once, and hands it
    // exactly intersect_box's entry distance; with a bound, no leaf entered beyond it.
    std::mt19937 rng(12);
    const MeshData soup = test::random_soup(rng, 800, -4.0f, 4.0f, 0.5f);
    const Bvh bvh = build_bvh(triangle_boxes(soup));
    for (int r = 0; r < 2000; ++r) {
        const vec3 o = random_in_box(rng, vec3(-6.0f), vec3(6.0f));
        vec3 d = random_unit(rng);
        if (r % 10 == 0) d = vec3(0.0f, r % 20 == 0 ? 1.0f : -1.0f, 0.0f);  // zero components
        const vec3 inv = safe_reciprocal(d);
        const float t_min = r % 3 == 0 ? 0.5f : 0.0f;
        const float t_max = r % 4 == 0 ? 5.0f : kInfinity;
        const float bound = r % 2 == 0 ? kInfinity : 3.0f;
        std::vector<int> visited(bvh.nodes.size(), 0);
        traverse_wide(bvh, o, inv, t_min, t_max, bound, [&](std::uint32_t index, const BvhNode& node, float entry) {
            ++visited[index];
            EXPECT_EQ(entry, intersect_box(node.box, o, inv, t_min, t_max));
            EXPECT_LE(entry, bound);
            return false;
        });
        for (std::size_t i = 0; i < bvh.nodes.size(); ++i) {
            if (!bvh.nodes[i].is_leaf()) continue;
            const float e = intersect_box(bvh.nodes[i].box, o, inv, t_min, t_max);
            EXPECT_EQ(visited[i], e != kInfinity && e <= bound ? 1 : 0) << "leaf " << i << ", ray " << r;
        }
        if (::testing::Test::HasFailure()) return;
    }
}

TEST(BvhWide, WalkStopsAtTheFirstTrue) {
    std::mt19937 rng(13);
    const MeshData soup = test::random_soup(rng, 300, -4.0f, 4.0f, 0.5f);
    const Bvh bvh = build_bvh(triangle_boxes(soup));
    // A ray through a triangle meets at least its leaf; told to stop, the walk visits one leaf.
    const uvec3 t = soup.triangles[0];
    const vec3 target = (soup.positions[t.x] + soup.positions[t.y] + soup.positions[t.z]) / 3.0f;
    const vec3 o(-10.0f, 0.0f, 0.0f), inv = safe_reciprocal(glm::normalize(target - o));
    for (const bool stop : {false, true}) {
        int calls = 0;
        traverse_wide(bvh, o, inv, 0.0f, kInfinity, kInfinity, [&](std::uint32_t, const BvhNode&, float) {
            ++calls;
            return stop;
        });
        if (stop) EXPECT_EQ(calls, 1);
        else EXPECT_GE(calls, 1);
    }
}

}  // namespace
}  // namespace celbound
