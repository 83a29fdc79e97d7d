// The BVH builder's structural invariants, its wide view and walks, and scene ray queries against brute
// force.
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

// ---------------------------------------------------------------------------------------------------------
// Scene ray queries against brute force

struct BruteHit {
    float t = kInfinity;
    float second_t = kInfinity;  // the nearest t of any other triangle
    std::uint32_t instance = kInvalidIndex;
    std::uint32_t triangle = 0;
    float b1 = 0.0f, b2 = 0.0f;
};

// Every non-degenerate triangle of every instance, tested with the ray taken into the instance's object space
// exactly as the scene does it: the BVH may only change how fast the answer comes, never the answer.
BruteHit brute_force(const Scene& scene, const Ray& ray) {
    BruteHit best;
    for (std::uint32_t i = 0; i < scene.instances().size(); ++i) {
        const Instance& inst = scene.instances()[i];
        const MeshData& d = scene.meshes()[inst.mesh]->data;
        const vec3 o = vec3(inst.world_to_object * vec4(ray.origin, 1.0f));
        const vec3 dir = mat3(inst.world_to_object) * ray.direction;
        const WatertightRay wray = make_watertight_ray(o, dir);
        for (std::uint32_t tri = 0; tri < d.triangles.size(); ++tri) {
            if (!test::kept_by_mesh(d, tri)) continue;
            const uvec3 t = d.triangles[tri];
            TriangleHit th;
            if (!intersect_triangle(wray, d.positions[t.x], d.positions[t.y], d.positions[t.z], ray.t_min,
                                    ray.t_max, th))
                continue;
            if (th.t < best.t) {
                best.second_t = best.t;
                best.t = th.t;
                best.instance = i;
                best.triangle = tri;
                best.b1 = th.b1;
                best.b2 = th.b2;
            } else if (th.t < best.second_t) {
                best.second_t = th.t;
            }
        }
    }
    return best;
}

// A random ray: half of them aimed at a random point of a random triangle (so that many hit), some with
// axis-aligned directions (zero components), some with a finite t_max.
Ray random_ray(std::mt19937& rng, const Scene& scene, const Bounds3& region) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    Ray ray;
    ray.origin = random_in_box(rng, region.lo, region.hi);
    const float kind = u(rng);
    if (kind < 0.5f) {
        const auto i = static_cast<std::uint32_t>(u(rng) * static_cast<float>(scene.instances().size())) %
                       static_cast<std::uint32_t>(scene.instances().size());
        const Instance& inst = scene.instances()[i];
        const MeshData& d = scene.meshes()[inst.mesh]->data;
        if (!d.triangles.empty()) {
            const auto tri = static_cast<std::size_t>(u(rng) * static_cast<float>(d.triangles.size())) %
                             d.triangles.size();
            float b1 = u(rng), b2 = u(rng);
            if (b1 + b2 > 1.0f) {
                b1 = 1.0f - b1;
                b2 = 1.0f - b2;
            }
            const uvec3 t = d.triangles[tri];
            const vec3 p = d.positions[t.x] * (1.0f - b1 - b2) + d.positions[t.y] * b1 + d.positions[t.z] * b2;
            const vec3 target = vec3(inst.object_to_world * vec4(p, 1.0f));
            const vec3 dir = target - ray.origin;
            if (glm::length(dir) > 1e-4f) ray.direction = glm::normalize(dir);
            else ray.direction = random_unit(rng);
        } else {
            ray.direction = random_unit(rng);
        }
    } else if (kind < 0.6f) {
        const int axis = static_cast<int>(u(rng) * 3.0f) % 3;
        ray.direction = vec3(0.0f);
        ray.direction[axis] = u(rng) < 0.5f ? -1.0f : 1.0f;
    } else {
        ray.direction = random_unit(rng);
    }
    if (u(rng) < 0.2f) ray.t_max = 1.0f + 20.0f * u(rng);
    if (u(rng) < 0.1f) ray.t_min = 0.5f * u(rng);
    return ray;
}

struct QueryCounts {
    int hits = 0;
    int unambiguous = 0;
};

QueryCounts compare_with_brute_force(Scene& scene, const Bounds3& region, int rays, std::uint32_t seed) {
    scene.prepare();
    std::mt19937 rng(seed);
    QueryCounts counts;
    int failures = 0;
    for (int r = 0; r < rays && failures < 10; ++r) {
        const Ray ray = random_ray(rng, scene, region);
        const BruteHit expected = brute_force(scene, ray);
        Hit hit;
        const bool found = scene.closest_hit(ray, hit);
        const bool any = scene.any_hit(ray);
        const bool expected_found = expected.instance != kInvalidIndex;
        const bool ok_found = found == expected_found && hit.found() == found && any == found;
        EXPECT_EQ(found, expected_found) << "ray " << r << " from (" << ray.origin.x << ", " << ray.origin.y << ", "
                                         << ray.origin.z << ") dir (" << ray.direction.x << ", " << ray.direction.y
                                         << ", " << ray.direction.z << ") brute t " << expected.t << " bvh t "
                                         << hit.t;
        EXPECT_EQ(hit.found(), found);
        EXPECT_EQ(any, found) << "any_hit disagrees with closest_hit, ray " << r;
        if (!ok_found) {
            ++failures;
            continue;
        }
        if (!found) continue;
        ++counts.hits;
        const float tol = 1e-5f * std::max(1.0f, expected.t);
        EXPECT_NEAR(hit.t, expected.t, tol) << "ray " << r;
        EXPECT_GT(hit.t, ray.t_min);
        EXPECT_LT(hit.t, ray.t_max);
        // The leaf reported holds the triangle.
        const Mesh& mesh = *scene.meshes()[scene.instances()[hit.instance].mesh];
        EXPECT_LT(hit.leaf, mesh.bvh.nodes.size());
        if (hit.leaf >= mesh.bvh.nodes.size()) {
            ++failures;
            continue;
        }
        const BvhNode& leaf = mesh.bvh.nodes[hit.leaf];
        EXPECT_TRUE(leaf.is_leaf());
        bool in_leaf = false;
        for (std::uint32_t k = leaf.first; k < leaf.first + leaf.count && k < mesh.bvh.primitives.size(); ++k)
            in_leaf = in_leaf || mesh.bvh.primitives[k] == hit.triangle;
        EXPECT_TRUE(in_leaf) << "hit.leaf does not hold hit.triangle, ray " << r;
        if (expected.second_t > expected.t + 1e-4f * std::max(1.0f, expected.t)) {
            ++counts.unambiguous;
            EXPECT_EQ(hit.instance, expected.instance) << "ray " << r;
            EXPECT_EQ(hit.triangle, expected.triangle) << "ray " << r;
            EXPECT_NEAR(hit.b1, expected.b1, 1e-5f);
            EXPECT_NEAR(hit.b2, expected.b2, 1e-5f);
            // t means the same distance in world space: the world hit point lies on the world triangle's plane.
            const Instance& inst = scene.instances()[hit.instance];
            const uvec3 t = mesh.data.triangles[hit.triangle];
            const vec3 w0 = vec3(inst.object_to_world * vec4(mesh.data.positions[t.x], 1.0f));
            const vec3 w1 = vec3(inst.object_to_world * vec4(mesh.data.positions[t.y], 1.0f));
            const vec3 w2 = vec3(inst.object_to_world * vec4(mesh.data.positions[t.z], 1.0f));
            const vec3 n = glm::normalize(glm::cross(w1 - w0, w2 - w0));
            const vec3 p = ray.origin + ray.direction * hit.t;
            EXPECT_NEAR(glm::dot(p - w0, n), 0.0f, 1e-3f * std::max(1.0f, glm::length(p))) << "ray " << r;
        }
        if (::testing::Test::HasFailure()) ++failures;
    }
    return counts;
}

Bounds3 region_around(const Scene& scene, float margin) {
    Bounds3 all;
    for (const Instance& inst : scene.instances()) {
        const Mesh& m = *scene.meshes()[inst.mesh];
        if (!is_empty(m.bounds)) grow(all, transform_bounds(inst.object_to_world, m.bounds));
    }
    all.lo -= vec3(margin);
    all.hi += vec3(margin);
    return all;
}

TEST(SceneQueries, SoupMatchesBruteForce) {
    std::mt19937 rng(2024);
    Scene scene;
    const auto m = scene.add_mesh(test::random_soup(rng, 600, -5.0f, 5.0f, 1.0f));
    scene.add_instance(m, mat4(1.0f), 0, {});
    const QueryCounts c = compare_with_brute_force(scene, region_around(scene, 2.0f), 10000, 11);
    EXPECT_GT(c.hits, 3000);
    EXPECT_GT(c.unambiguous, 2500);
}

TEST(SceneQueries, TransformedInstancesMatchBruteForce) {
    std::mt19937 rng(77);
    Scene scene;
    const auto soup = scene.add_mesh(test::random_soup(rng, 200, -2.0f, 2.0f, 0.6f));
    const auto sphere = scene.add_mesh(test::uv_sphere(1.5f, 16, 8));
    const auto plane = scene.add_mesh(test::grid(8, 0.5f, -2.0f, 0.1f, 5));
    using test::rotate;
    using test::scale;
    using test::translate;
    // Rotation; non-uniform scale; negative (mirroring) scale; a sheared matrix; a plain translation.
    scene.add_instance(soup, translate(vec3(0, 0, 0)) * rotate(0.7f, glm::normalize(vec3(1, 2, 3))), 0, {});
    scene.add_instance(sphere, translate(vec3(4, 1, -1)) * rotate(1.1f, vec3(0, 0, 1)) * scale(vec3(1.0f, 3.0f, 0.5f)),
                       1, {});
    scene.add_instance(plane, translate(vec3(-3, 2, 1)) * rotate(-0.4f, vec3(1, 0, 0)) * scale(vec3(-1.0f, 1.5f, 2.0f)),
                       2, {});
    mat4 shear(1.0f);
    shear[1][0] = 0.6f;  // x += 0.6 y
    shear[2][1] = -0.3f;
    scene.add_instance(sphere, translate(vec3(-2, -4, 2)) * shear * scale(vec3(0.7f, -1.2f, 1.0f)), 3, {});
    scene.add_instance(soup, translate(vec3(3, -3, 3)) * rotate(2.5f, vec3(0, 1, 0)) * scale(vec3(2.0f, 0.5f, -1.0f)),
                       4, {});
    const QueryCounts c = compare_with_brute_force(scene, region_around(scene, 3.0f), 10000, 12);
    EXPECT_GT(c.hits, 3000);
    EXPECT_GT(c.unambiguous, 2500);
}

TEST(SceneQueries, OverlappingInstancesAndSharedEdges) {
    // Two instances of one grid at the same place (every hit is ambiguous between them), and a grid whose
    // rays often land on shared edges: hit/no-hit and t must still agree with brute force.
    Scene scene;
    const auto g = scene.add_mesh(test::grid(16, 0.25f, -2.0f));
    scene.add_instance(g, mat4(1.0f), 0, {});
    scene.add_instance(g, mat4(1.0f), 1, {});
    scene.add_instance(g, test::translate(vec3(0, 0, 1)) * test::rotate(0.3f, vec3(0, 0, 1)), 2, {});
    const QueryCounts c = compare_with_brute_force(scene, region_around(scene, 3.0f), 10000, 13);
    EXPECT_GT(c.hits, 3000);
}

TEST(SceneQueries, RaysAtExactGridVerticesFindTheGrid) {
    // Hits exactly on vertices and edges of an axis-aligned grid lie on the faces of the BVH's boxes: the box
    // test must not lose them to rounding where the watertight triangle test finds them.
    Scene scene;
    const int n = 16;
    const float step = 0.2f;
    const auto g = scene.add_mesh(test::grid(n, step, -1.6f));
    scene.add_instance(g, mat4(1.0f), 0, {});
    scene.add_instance(g, test::translate(vec3(0.0f, 0.0f, -2.0f)) * test::scale(vec3(1.0f, 1.0f, -1.0f)), 1, {});
    scene.prepare();
    std::mt19937 rng(21);
    const MeshData& d = scene.meshes()[g]->data;
    int tested = 0;
    for (int r = 0; r < 14000; ++r) {
        const std::size_t v = static_cast<std::size_t>(rng() % d.positions.size());
        vec3 target = d.positions[v];
        if (r % 2) target = 0.5f * (target + d.positions[(v + 1) % d.positions.size()]);
        if (std::abs(target.x) > 1.55f || std::abs(target.y) > 1.55f) continue;  // interior only
        Ray ray;
        ray.origin = target + random_in_box(rng, vec3(-3.0f, -3.0f, 0.5f), vec3(3.0f, 3.0f, 4.0f));
        ray.direction = glm::normalize(target - ray.origin);
        const BruteHit expected = brute_force(scene, ray);
        ASSERT_NE(expected.instance, kInvalidIndex) << "the brute-force test itself let a ray slip through";
        Hit hit;
        ASSERT_TRUE(scene.closest_hit(ray, hit)) << "ray " << r << " at (" << target.x << ", " << target.y << ")";
        EXPECT_NEAR(hit.t, expected.t, 1e-5f * expected.t);
        ASSERT_TRUE(scene.any_hit(ray)) << "ray " << r;
        ++tested;
    }
    EXPECT_GT(tested, 10000);
}

TEST(SceneQueries, ManyInstancesOfOneMesh) {
    // A top level with many leaves: a 4 x 4 x 2 array of rotated, squashed small spheres.
    Scene scene;
    const auto s = scene.add_mesh(test::uv_sphere(0.4f, 8, 4));
    std::int32_t id = 0;
    for (int z = 0; z < 2; ++z)
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 4; ++x, ++id)
                scene.add_instance(s,
                                   test::translate(vec3(x, y, z)) * test::rotate(0.3f * static_cast<float>(id), vec3(1, 1, 0)) *
                                       test::scale(vec3(1.0f, 0.5f + 0.1f * static_cast<float>(id % 5), 1.0f)),
                                   id, {});
    const QueryCounts c = compare_with_brute_force(scene, region_around(scene, 1.0f), 10000, 14);
    EXPECT_GT(c.hits, 3000);
}

TEST(SceneQueries, TiesGoToTheLowerInstanceAndTriangle) {
    // Exact ties in t: the same triangles twice in one mesh, and two instances of it at one place. The
    // closest-hit rule (hit_order.hpp) gives the lower instance, then the lower triangle, whatever order the
    // traversal found them in.
    MeshData d = test::grid(4, 0.5f, -1.0f);
    const std::size_t n = d.triangles.size();
    for (std::size_t i = 0; i < n; ++i) d.triangles.push_back(d.triangles[i]);
    Scene scene;
    const auto m = scene.add_mesh(d);
    scene.add_instance(m, test::translate(vec3(0.0f, 0.0f, -1.0f)), 0, {});
    scene.add_instance(m, test::translate(vec3(0.0f, 0.0f, -1.0f)), 1, {});
    scene.prepare();
    std::mt19937 rng(5);
    int hits = 0;
    for (int r = 0; r < 2000; ++r) {
        Ray ray;
        ray.origin = random_in_box(rng, vec3(-1.0f, -1.0f, 1.0f), vec3(1.0f, 1.0f, 3.0f));
        const vec3 target = random_in_box(rng, vec3(-0.9f, -0.9f, -1.0f), vec3(0.9f, 0.9f, -1.0f));
        ray.direction = glm::normalize(target - ray.origin);
        Hit hit;
        if (!scene.closest_hit(ray, hit)) continue;
        ++hits;
        EXPECT_EQ(hit.instance, 0u) << "ray " << r;
        EXPECT_LT(hit.triangle, n) << "ray " << r;
    }
    EXPECT_GT(hits, 1900);
}

TEST(SceneQueries, ObjectSpaceIsGlmsTransform) {
    // to_object_space writes out glm's m * vec4(o, 1) and mat3(m) * d; the kernels repeat its operations.
    std::mt19937 rng(8);
    std::uniform_real_distribution<float> u(-3.0f, 3.0f);
    for (int i = 0; i < 2000; ++i) {
        Instance inst;
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r) inst.world_to_object[c][r] = r == 3 ? (c == 3 ? 1.0f : 0.0f) : u(rng);
        const vec3 o(u(rng), u(rng), i % 5 == 0 ? -0.0f : u(rng)), d = random_unit(rng);
        const ObjectRay r = to_object_space(inst, o, d);
        const vec3 go = vec3(inst.world_to_object * vec4(o, 1.0f));
        const vec3 gd = mat3(inst.world_to_object) * d;
        EXPECT_EQ(std::memcmp(&r.origin, &go, sizeof(vec3)), 0);
        EXPECT_EQ(std::memcmp(&r.direction, &gd, sizeof(vec3)), 0);
    }
}

TEST(SceneQueries, SurfacesAtIsSurfaceAt) {
    // The batched surface points against surface_at: smooth and flat meshes, mirrored and squashed instances,
    // uv coordinates, zero, cancelling and overflowing vertex normals (the fallbacks), hits from both sides.
    Scene scene;
    std::mt19937 build_rng(10);
    const auto soup = scene.add_mesh(test::random_soup(build_rng, 300, -1.5f, 1.5f, 0.5f));
    const auto sphere = scene.add_mesh(test::uv_sphere(1.0f, 24, 12));
    scene.add_instance(soup, test::rotate(0.7f, glm::normalize(vec3(1, 2, 3))), 0, {});
    scene.add_instance(sphere, test::translate(vec3(2.5f, 1, -0.5f)) * test::scale(vec3(1.0f, 2.0f, 0.5f)), 1, {});
    scene.add_instance(sphere, test::translate(vec3(-1, -2.5f, 1)) * test::scale(vec3(0.7f, -1.2f, 1.0f)), 2, {});
    MeshData odd = test::grid(6, 0.5f, -1.5f, 0.1f, 3);
    odd.normals.assign(odd.positions.size(), vec3(0.0f, 0.0f, 1.0f));
    for (std::size_t v = 0; v < odd.normals.size(); v += 3) odd.normals[v] = vec3(0.0f);  // zero
    for (std::size_t v = 1; v < odd.normals.size(); v += 5) odd.normals[v] = vec3(0, 0, -1);  // cancelling
    for (const vec3& p : odd.positions) odd.uvs.push_back(vec2(p.x, p.y));
    const auto m = scene.add_mesh(odd);
    scene.add_instance(m, test::translate(vec3(0, 0, 3)) * test::scale(vec3(1e-3f, 2.0f, -1.0f)), 100, {});
    scene.add_instance(m, test::translate(vec3(0, 0, -3)) * test::rotate(1.0f, vec3(1, 0, 0)), 101, {});
    odd.normals.assign(odd.positions.size(), vec3(0.0f));  // no usable normal anywhere: ns = ng
    const mat4 right = test::translate(vec3(3, 0, 0)) * test::rotate(0.5f * kPi, vec3(0, 1, 0));
    scene.add_instance(scene.add_mesh(odd), right, 102, {});
    odd.normals.assign(odd.positions.size(), vec3(3e38f, -3e38f, 3e38f));  // overflows when interpolated
    const mat4 left = test::translate(vec3(-3, 0, 0)) * test::rotate(-0.5f * kPi, vec3(0, 1, 0));
    scene.add_instance(scene.add_mesh(odd), left, 103, {});
    scene.prepare();
    std::mt19937 rng(11);
    std::vector<Ray> rays;
    for (int i = 0; i < 6000; ++i) {
        Ray r;
        r.origin = random_in_box(rng, vec3(-6.0f), vec3(6.0f));
        r.direction = i % 2 ? random_unit(rng) : glm::normalize(random_in_box(rng, vec3(-1.5f), vec3(1.5f)) - r.origin);
        rays.push_back(r);
    }
    std::vector<Hit> hits(rays.size());
    int found = 0;
    for (std::size_t i = 0; i < rays.size(); ++i) found += scene.closest_hit(rays[i], hits[i]);
    ASSERT_GT(found, 2000);
    for (std::size_t size : {std::size_t{64}, std::size_t{5}, std::size_t{1}}) {
        std::vector<SurfacePoint> got(rays.size());
        for (std::size_t first = 0; first < rays.size(); first += size) {
            const std::size_t n = std::min(size, rays.size() - first);
            scene.surfaces_at(std::span<const Ray>(rays.data() + first, n),
                              std::span<const Hit>(hits.data() + first, n), std::span<SurfacePoint>(got.data() + first, n));
        }
        int failures = 0;
        for (std::size_t i = 0; i < rays.size() && failures < 5; ++i) {
            if (!hits[i].found()) continue;
            const SurfacePoint want = scene.surface_at(rays[i], hits[i]);
            const SurfacePoint& g = got[i];
            const bool same = std::memcmp(&g.position, &want.position, sizeof(vec3)) == 0 &&
                              std::memcmp(&g.geometric_normal, &want.geometric_normal, sizeof(vec3)) == 0 &&
                              std::memcmp(&g.shading_normal, &want.shading_normal, sizeof(vec3)) == 0 &&
                              std::memcmp(&g.uv, &want.uv, sizeof(vec2)) == 0 && g.back_facing == want.back_facing &&
                              g.material == want.material && g.object_id == want.object_id;
            if (!same) {
                ++failures;
                ADD_FAILURE() << "hit " << i << " (instance " << hits[i].instance << ", triangle " << hits[i].triangle
                              << "): shading normal " << g.shading_normal.x << " " << g.shading_normal.y << " "
                              << g.shading_normal.z << " vs " << want.shading_normal.x << " " << want.shading_normal.y
                              << " " << want.shading_normal.z;
            }
        }
    }
}

TEST(SceneQueries, EmptyScenesHitNothing) {
    Scene empty;
    empty.prepare();
    Hit hit;
    Ray ray;
    EXPECT_FALSE(empty.closest_hit(ray, hit));
    EXPECT_FALSE(hit.found());
    EXPECT_FALSE(empty.any_hit(ray));

    // A mesh with no triangles at all, instanced.
    Scene none;
    none.add_instance(none.add_mesh(MeshData{}), mat4(1.0f), 0, {});
    none.prepare();
    EXPECT_FALSE(none.closest_hit(ray, hit));
    EXPECT_FALSE(none.any_hit(ray));
}

// ---------------------------------------------------------------------------------------------------------
// Degenerate triangles

MeshData mesh_with_degenerates() {
    MeshData d = test::quad(-1, -1, 1, 1, -3);  // triangles 0, 1 are fine
    const auto base = static_cast<std::uint32_t>(d.positions.size());
    d.positions.push_back(vec3(0, 0, -2));      // base
    d.positions.push_back(vec3(0.5f, 0, -2));   // base + 1
    d.positions.push_back(vec3(1.0f, 0, -2));   // base + 2: collinear with the two above
    d.positions.push_back(vec3(0, 0, -2));      // base + 3: a duplicate of base
    d.positions.push_back(vec3(1e-30f, 0, -2)); // base + 4: underflowing area
    d.positions.push_back(vec3(0, 1e-30f, -2)); // base + 5
    d.triangles.push_back(uvec3(base, base, base + 1));         // repeated index
    d.triangles.push_back(uvec3(base, base + 1, base + 2));     // collinear
    d.triangles.push_back(uvec3(base, base + 3, base + 1));     // coincident positions
    d.triangles.push_back(uvec3(base, base + 4, base + 5));     // area underflows in float
    d.triangles.push_back(uvec3(0, 1, base + 2));                // fine: meets y = 0 only at (1, 0, -2)
    return d;
}

TEST(Degenerates, SkippedAndCounted) {
    Mesh mesh = make_mesh(mesh_with_degenerates());
    EXPECT_TRUE(ensure_built(mesh));
    EXPECT_FALSE(ensure_built(mesh));
    EXPECT_EQ(mesh.degenerate_count, 4u);
    ASSERT_EQ(mesh.bvh.primitives.size(), 3u);
    std::vector<std::uint32_t> prims = mesh.bvh.primitives;
    std::sort(prims.begin(), prims.end());
    EXPECT_EQ(prims, (std::vector<std::uint32_t>{0, 1, 6}));
    ASSERT_EQ(mesh.leaf_vertices.size(), 3u);
    for (std::size_t k = 0; k < 3; ++k) {
        const uvec3 t = mesh.data.triangles[mesh.bvh.primitives[k]];
        EXPECT_EQ(mesh.leaf_vertices[k][0], mesh.data.positions[t.x]);
        EXPECT_EQ(mesh.leaf_vertices[k][1], mesh.data.positions[t.y]);
        EXPECT_EQ(mesh.leaf_vertices[k][2], mesh.data.positions[t.z]);
    }
}

TEST(Degenerates, SceneCountsOncePerMeshAndNeverHitsThem) {
    Scene scene;
    const auto m = scene.add_mesh(mesh_with_degenerates());
    scene.add_instance(m, mat4(1.0f), 0, {});
    scene.add_instance(m, test::translate(vec3(5, 0, 0)), 1, {});
    MeshData all_bad;
    all_bad.positions = {vec3(0.0f), vec3(1, 0, 0), vec3(2, 0, 0)};
    all_bad.triangles = {uvec3(0, 1, 2), uvec3(0, 0, 0)};
    const auto bad = scene.add_mesh(all_bad);
    scene.add_instance(bad, mat4(1.0f), 2, {});
    scene.prepare();
    EXPECT_EQ(scene.degenerate_triangle_count(), 6u);
    EXPECT_EQ(scene.triangle_count(), 7u + 2u);
    EXPECT_TRUE(scene.meshes()[bad]->bvh.nodes.empty());

    // Rays straight down onto the degenerate triangles' line land on the quad below (z = -3), not on them.
    for (float x : {0.0f, 0.25f, 0.5f, 0.75f}) {
        Ray ray;
        ray.origin = vec3(x, 0.0f, 0.0f);
        ray.direction = vec3(0, 0, -1);
        Hit hit;
        ASSERT_TRUE(scene.closest_hit(ray, hit));
        EXPECT_NEAR(hit.t, 3.0f, 1e-5f);
        EXPECT_LT(hit.triangle, 2u);
    }
    // The all-degenerate mesh never hits.
    Ray ray;
    ray.origin = vec3(1, 0, 1);
    ray.direction = vec3(0, 0, -1);
    ray.t_max = 2.0f;
    Hit hit;
    EXPECT_FALSE(scene.closest_hit(ray, hit));
}

TEST(SceneInput, RejectsMalformedMeshesAndTransforms) {
    Scene scene;
    MeshData d = test::quad(0, 0, 1, 1, 0);
    d.triangles.push_back(uvec3(0, 1, 4));
    EXPECT_THROW(scene.add_mesh(d), InvalidArgument);
    d = test::quad(0, 0, 1, 1, 0);
    d.positions[1].y = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(scene.add_mesh(d), InvalidArgument);
    d = test::quad(0, 0, 1, 1, 0);
    d.normals = {vec3(0, 0, 1)};
    EXPECT_THROW(scene.add_mesh(d), InvalidArgument);
    const auto m = scene.add_mesh(test::quad(0, 0, 1, 1, 0));
    EXPECT_THROW(scene.add_instance(m + 1, mat4(1.0f), 0, {}), InvalidArgument);
    EXPECT_THROW(scene.add_instance(m, test::scale(vec3(1, 0, 1)), 0, {}), InvalidArgument);
    mat4 bad(1.0f);
    bad[3][0] = kInfinity;
    EXPECT_THROW(scene.add_instance(m, bad, 0, {}), InvalidArgument);
}

}  // namespace
}  // namespace celbound
