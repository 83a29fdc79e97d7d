// The pruning hierarchies (prune/hierarchy.hpp), checked by sampling on random meshes of both kinds: every
// node's box holds its triangles, its normal cone every sampled shading normal of them, the leaves
// partition the kept triangles, children lie inside their parent and the slot masks and deviations hold.
#include "prune/hierarchy.hpp"

#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <vector>

namespace celbound {
namespace {

bool box_inside(const Bounds3& inner, const Bounds3& outer) {
    return glm::all(glm::greaterThanEqual(inner.lo, outer.lo)) && glm::all(glm::lessThanEqual(inner.hi, outer.hi));
}

// Vertex normals for a mesh: near the smooth normal, sometimes far off, zero or pointing inward.
void add_random_normals(std::mt19937& rng, MeshData& d, int style) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<vec3> sum(d.positions.size(), vec3(0.0f));
    for (const uvec3& t : d.triangles) {
        const vec3 n = glm::cross(d.positions[t.y] - d.positions[t.x], d.positions[t.z] - d.positions[t.x]);
        sum[t.x] += n;
        sum[t.y] += n;
        sum[t.z] += n;
    }
    d.normals.assign(d.positions.size(), vec3(0.0f, 0.0f, 1.0f));
    for (std::size_t v = 0; v < sum.size(); ++v) {
        vec3 n = unit_vector(sum[v], vec3(0.0f, 0.0f, 1.0f)) + (style == 0 ? 0.3f : 0.05f) * test::random_unit(rng);
        if (style == 2 && u(rng) < 0.05f) n = vec3(0.0f);       // zero: adds nothing to the interpolation
        if (style == 2 && u(rng) < 0.03f) n = -n;               // inward
        d.normals[v] = n * (0.5f + 2.0f * u(rng));              // not unit length, as given by a user
    }
}

// The shading normal Scene::surface_at interpolates at barycentrics (b1, b2), in object space and
// before it is turned to the ray: the face normal where the interpolation gives none.
vec3 object_shading_normal(const MeshData& d, std::uint32_t triangle, float b1, float b2) {
    const uvec3 t = d.triangles[triangle];
    const vec3 ng = face_normal(d, triangle);
    if (d.normals.empty()) return ng;
    const float b0 = 1.0f - b1 - b2;
    const vec3 n = unit_vector(d.normals[t.x] * b0 + d.normals[t.y] * b1 + d.normals[t.z] * b2, vec3(0.0f));
    return n == vec3(0.0f) ? ng : n;
}

struct Counts {
    std::size_t meshes = 0, nodes = 0, leaves = 0, normals = 0, bounded_cones = 0;
};

void check_hierarchy(std::mt19937& rng, const Mesh& mesh, const PruneHierarchy& h, Counts& counts) {
    const MeshData& d = mesh.data;
    const auto tri_count = static_cast<std::uint32_t>(d.triangles.size());
    ++counts.meshes;
    ASSERT_FALSE(h.nodes.empty());
    ASSERT_EQ(h.leaf_of_triangle.size(), d.triangles.size());
    EXPECT_EQ(h.nodes[0].parent, kInvalidIndex);

    // Each node's triangles, gathered from leaf_of_triangle up the parent links (so that every triangle
    // counts once in each of its ancestors and nowhere else).
    std::vector<std::vector<std::uint32_t>> under(h.nodes.size());
    for (std::uint32_t t = 0; t < tri_count; ++t) {
        const std::uint32_t leaf = h.leaf_of_triangle[t];
        if (!test::kept_by_mesh(d, t)) {
            EXPECT_EQ(leaf, kInvalidIndex) << "degenerate triangle " << t << " in a leaf";
            continue;
        }
        ASSERT_LT(leaf, h.nodes.size()) << "kept triangle " << t << " in no leaf";
        ASSERT_TRUE(h.nodes[leaf].is_leaf()) << "triangle " << t << " maps to inner node " << leaf;
        for (std::uint32_t n = leaf; n != kInvalidIndex; n = h.nodes[n].parent) under[n].push_back(t);
    }
    // The root holds every kept triangle: leaves partition them (leaf_of_triangle gives each one leaf).
    std::uint32_t kept = 0;
    for (std::uint32_t t = 0; t < tri_count; ++t) kept += test::kept_by_mesh(d, t) ? 1 : 0;
    EXPECT_EQ(under[0].size(), kept);

    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<std::uint32_t> reached(h.nodes.size(), 0);
    reached[0] = 1;
    for (std::uint32_t n = 0; n < h.nodes.size(); ++n) {
        const PruneNode& node = h.nodes[n];
        ++counts.nodes;
        EXPECT_EQ(reached[n], 1u) << "node " << n << " reached " << reached[n] << " times from the root";
        if (node.is_leaf()) {
            ++counts.leaves;
            EXPECT_FALSE(under[n].empty()) << "empty leaf " << n;
        } else {
            ASSERT_LE(node.first_child + node.child_count, h.nodes.size());
            EXPECT_GT(node.first_child, n) << "children come after their parent";
            std::size_t child_triangles = 0;
            for (std::uint32_t c = node.first_child; c < node.first_child + node.child_count; ++c) {
                const PruneNode& child = h.nodes[c];
                ++reached[c];
                EXPECT_EQ(child.parent, n) << "child " << c;
                EXPECT_TRUE(box_inside(child.box, node.box)) << "child " << c << " outside parent " << n;
                EXPECT_EQ(child.slot_mask & ~node.slot_mask, 0u) << "child " << c;
                EXPECT_TRUE(!child.high_slots || node.high_slots);
                if (node.cone.half_angle < kPi && !child.cone.is_empty()) {
                    EXPECT_LE(angle_between(node.cone.axis, child.cone.axis) + child.cone.half_angle,
                              node.cone.half_angle + 1e-4f)
                        << "child " << c << "'s cone outside parent " << n << "'s";
                }
                child_triangles += under[c].size();
            }
            EXPECT_EQ(child_triangles, under[n].size()) << "node " << n << ": children's triangles are not its";
        }
        if (node.cone.half_angle < kPi) ++counts.bounded_cones;
        for (const std::uint32_t t : under[n]) {
            const uvec3 tri = d.triangles[t];
            for (const std::uint32_t v : {tri.x, tri.y, tri.z}) {
                const vec3& p = d.positions[v];
                ASSERT_TRUE(box_inside(Bounds3{p, p}, node.box)) << "node " << n << " misses a vertex of triangle " << t;
            }
            const std::uint32_t slot = d.material_slots.empty() ? 0u : d.material_slots[t];
            if (slot < 64) EXPECT_NE(node.slot_mask & (std::uint64_t{1} << slot), 0u) << "node " << n << " slot " << slot;
            else EXPECT_TRUE(node.high_slots) << "node " << n;
            if (node.cone.half_angle >= kPi) continue;  // any direction
            ASSERT_FALSE(node.cone.is_empty());
            const vec3 ng = face_normal(d, t);
            // The face normal, the corners' and edge midpoints' normals, and random interior points.
            const float bary[7][2] = {{0, 0}, {1, 0}, {0, 1}, {0.5f, 0}, {0, 0.5f}, {0.5f, 0.5f}, {1.0f / 3, 1.0f / 3}};
            for (int s = -1; s < 15; ++s) {
                float b1, b2;
                if (s >= 0 && s < 7) {
                    b1 = bary[s][0];
                    b2 = bary[s][1];
                } else {
                    b1 = u(rng);
                    b2 = u(rng);
                    if (b1 + b2 > 1.0f) {
                        b1 = 1.0f - b1;
                        b2 = 1.0f - b2;
                    }
                }
                const vec3 ns = s < 0 ? ng : object_shading_normal(d, t, b1, b2);
                ++counts.normals;
                ASSERT_LE(angle_between(node.cone.axis, ns), node.cone.half_angle + 1e-5f)
                    << "node " << n << " triangle " << t << " sample " << s << " (" << b1 << ", " << b2 << ")";
            }
        }
    }
}

MeshData random_mesh(std::mt19937& rng, int which) {
    std::uniform_int_distribution<std::uint32_t> slot(0, 70);
    MeshData d;
    switch (which % 5) {
        case 0: d = test::random_soup(rng, 300, -5.0f, 5.0f, 0.8f); break;
        case 1: d = test::grid(14, 0.4f, -3.0f, 0.12f, static_cast<std::uint32_t>(rng())); break;
        case 2: d = test::uv_sphere(1.5f, 20, 10); break;
        case 3: d = test::grid(10, 1.0f, 0.0f, 0.3f, static_cast<std::uint32_t>(rng())); break;
        default: {
            // Clustered soup with a few degenerate (repeated-vertex) triangles.
            d = test::random_soup(rng, 200, -1.0f, 1.0f, 0.2f);
            for (std::size_t i = 0; i < d.triangles.size(); i += 17) d.triangles[i].z = d.triangles[i].y;
        }
    }
    if (which % 5 != 2) add_random_normals(rng, d, which % 3);
    if (which % 2 == 0)
        for (std::size_t i = 0; i < d.triangles.size(); ++i) d.material_slots.push_back(slot(rng) % (which % 4 == 0 ? 3 : 71));
    return d;
}

TEST(PruneHierarchy, NodesHoldTheirTrianglesAndSampledNormals) {
    std::mt19937 rng(2024);
    Counts counts;
    for (int which = 0; which < 20; ++which) {
        Mesh mesh = make_mesh(random_mesh(rng, which));
        ensure_built(mesh, which % 3 == 0 ? 1.0f : 0.0f);  // plain SAH and the cone-weighted split
        const HierarchyOptions bvh{HierarchyKind::Bvh, 10, 8};
        const HierarchyOptions octree{HierarchyKind::Octree, 2 + which % 9, static_cast<std::uint32_t>(1 + which % 12)};
        for (const HierarchyOptions& options : {bvh, octree}) {
            const PruneHierarchy h = build_prune_hierarchy(mesh, options);
            EXPECT_EQ(h.kind, options.kind);
            if (options.kind == HierarchyKind::Bvh) {
                EXPECT_EQ(h.nodes.size(), mesh.bvh.nodes.size());
            }
            SCOPED_TRACE("mesh " + std::to_string(which) + (options.kind == HierarchyKind::Bvh ? " bvh" : " octree"));
            check_hierarchy(rng, mesh, h, counts);
        }
    }
    std::printf("hierarchies: %zu meshes, %zu nodes (%zu leaves, %zu with a bounded cone), %zu normals sampled\n",
                counts.meshes, counts.nodes, counts.leaves, counts.bounded_cones, counts.normals);
    EXPECT_GT(counts.bounded_cones, counts.nodes / 4);  // the cone check is not vacuous
    EXPECT_GT(counts.normals, 100000u);
}

// Octrees cut off at depth 0 to 2, or with cells of any size as leaves, still partition and bound.
TEST(PruneHierarchy, ShallowAndCoarseOctreesStillHold) {
    std::mt19937 rng(77);
    Counts counts;
    Mesh mesh = make_mesh(test::random_soup(rng, 120, -2.0f, 2.0f, 0.5f));
    ensure_built(mesh);
    for (const int depth : {0, 1, 2})
        for (const std::uint32_t min_primitives : {0u, 1u, 1000u}) {
            SCOPED_TRACE("depth " + std::to_string(depth) + " min " + std::to_string(min_primitives));
            check_hierarchy(rng, mesh, build_prune_hierarchy(mesh, HierarchyOptions{HierarchyKind::Octree, depth, min_primitives}),
                            counts);
        }
    EXPECT_EQ(counts.meshes, 9u);
}

// Large triangles split into cells: every point of a triangle, and every point near it within the
// tolerance locate_leaf is given, finds a leaf cell of that triangle whose box and normal cone (and every
// ancestor's) hold the point and its shading normal.
TEST(PruneHierarchy, CellsHoldThePointsTheyAreFoundFor) {
    std::mt19937 rng(31);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::size_t cells = 0, points = 0, refused = 0;
    for (int which = 0; which < 6; ++which) {
        MeshData d = which % 3 == 0 ? test::grid(3, 2.0f, -3.0f, 0.4f, static_cast<std::uint32_t>(rng()))
                     : which % 3 == 1 ? test::uv_sphere(1.5f, 8, 4)
                                      : test::quad(-2.0f, -1.0f, 0.5f, 3.0f, 2.0f);
        if (which % 3 != 1) add_random_normals(rng, d, which % 2);
        Mesh mesh = make_mesh(std::move(d));
        ensure_built(mesh);
        const HierarchyKind kind = which < 3 ? HierarchyKind::Bvh : HierarchyKind::Octree;
        const PruneHierarchy h = build_prune_hierarchy(mesh, HierarchyOptions{kind, 10, 4}, 100000);
        ASSERT_FALSE(h.cells.empty()) << "mesh " << which;
        cells += h.cells.size();
        EXPECT_EQ(h.receiver_count(), mesh.data.triangles.size() + h.cells.size());
        const MeshData& md = mesh.data;
        for (std::uint32_t t = 0; t < md.triangles.size(); ++t) {
            const std::uint32_t root = h.leaf_of_triangle[t];
            if (root == kInvalidIndex || h.nodes[root].cell == kInvalidIndex) continue;
            EXPECT_EQ(h.cells[h.nodes[root].cell].level, 0u);
            const uvec3 tri = md.triangles[t];
            for (int k = 0; k < 400; ++k) {
                double b1 = u(rng), b2 = u(rng);
                if (b1 + b2 > 1.0) {
                    b1 = 1.0 - b1;
                    b2 = 1.0 - b2;
                }
                // Where the pixel's position says the hit is, and where the hit really is (its normal's):
                // each of the three coordinates within `tolerance` of the first.
                const double tolerance = k % 2 ? 1e-3 : 0.0;
                const double h1 = b1 + 0.5 * tolerance * (2.0 * u(rng) - 1.0);
                const double h2 = b2 + 0.5 * tolerance * (2.0 * u(rng) - 1.0);
                const std::uint32_t leaf = locate_leaf(h, t, glm::dvec3(1.0 - b1 - b2, b1, b2), tolerance);
                if (leaf == kInvalidIndex) {
                    ++refused;
                    continue;
                }
                ++points;
                ASSERT_TRUE(h.nodes[leaf].is_leaf());
                ASSERT_NE(h.nodes[leaf].cell, kInvalidIndex);
                ASSERT_EQ(h.cells[h.nodes[leaf].cell].triangle, t);
                const vec3 p = vec3(glm::dvec3(md.positions[tri.x]) * (1.0 - h1 - h2) +
                                    glm::dvec3(md.positions[tri.y]) * h1 + glm::dvec3(md.positions[tri.z]) * h2);
                const vec3 ns = object_shading_normal(md, t, static_cast<float>(h1), static_cast<float>(h2));
                for (std::uint32_t n = leaf; n != kInvalidIndex; n = h.nodes[n].parent) {
                    const PruneNode& node = h.nodes[n];
                    ASSERT_TRUE(box_inside(Bounds3{p, p}, node.box)) << "mesh " << which << " node " << n;
                    if (node.cone.half_angle < kPi) {
                        ASSERT_LE(angle_between(node.cone.axis, ns), node.cone.half_angle + 1e-5f)
                            << "mesh " << which << " node " << n << " at (" << h1 << ", " << h2 << ")";
                    }
                }
            }
        }
    }
    std::printf("cells: %zu, %zu points located, %zu refused\n", cells, points, refused);
    EXPECT_GT(points, 1000u);
    EXPECT_LT(refused, points / 20);  // a thousandth of the triangle is well within the cells' growth
}

// A mesh instanced many times gets no cells (its budget is small), and a budget of 0 none at all.
TEST(PruneHierarchy, CellBudgetLimitsTheSplit) {
    Mesh mesh = make_mesh(test::quad(-2.0f, -1.0f, 0.5f, 3.0f, 2.0f));
    ensure_built(mesh);
    const HierarchyOptions bvh{HierarchyKind::Bvh, 10, 4};
    EXPECT_TRUE(build_prune_hierarchy(mesh, bvh, 0).cells.empty());
    EXPECT_TRUE(build_prune_hierarchy(mesh, bvh, 9).cells.empty());  // one level of two triangles is 10 nodes
    EXPECT_EQ(build_prune_hierarchy(mesh, bvh, 10).cells.size(), 10u);
    EXPECT_EQ(build_prune_hierarchy(mesh, bvh, 1 << 20).cells.size(), 2u * (1 + 4 + 16 + 64 + 256));
}

}  // namespace
}  // namespace celbound
