// The pruning hierarchy of a mesh: nodes with a box, a normal cone and the material slots under them,
// built either from the mesh's BVH (same topology) or as an octree. Object space; the prune pass takes
// nodes into world space per instance.
#pragma once

#include "celbound/cone.hpp"
#include "celbound/mesh.hpp"
#include "celbound/settings.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace celbound {

struct PruneNode {
    Bounds3 box;
    NormalCone cone;  // holds every shading normal of the node's triangles (see build notes)
    std::uint64_t slot_mask = 0;  // material slots 0..63 under the node
    bool high_slots = false;      // some slot >= 64 lies under the node
    std::uint32_t parent = kInvalidIndex;
    std::uint32_t first_child = 0;  // children are contiguous, and come after their parent
    std::uint32_t child_count = 0;  // 0: leaf
    std::uint32_t cell = kInvalidIndex;  // the node is this cell of one triangle (PruneHierarchy::cells)
    bool is_leaf() const { return child_count == 0; }
};

// A cell: a part of one large triangle, split further as a quadtree of its barycentric domain (four
// children per cell: its three corner triangles, then the middle one), so that a shadow or band edge
// across a large triangle (a ground plane, a wall) leaves the rest of it prunable. A cell's box, normal
// cone and visibility proofs hold for the cell grown by kCellGrowth about its centre, which covers every
// point a pixel assigned to it can stand for (locate_leaf).
struct PruneCell {
    std::uint32_t triangle = 0;
    std::uint32_t level = 0;                 // 0: the whole triangle; each level halves its edges
    std::array<glm::dvec2, 3> corners{};     // the triangle's (b1, b2) at the cell's corners, before growth
};

// How far a cell is grown about its centroid (a factor 1 + kCellGrowth): in the cell's own barycentric
// coordinates, the grown cell holds every point whose coordinates are all at least −kCellGrowth / 3.
inline constexpr double kCellGrowth = 0.05;

// The corners of the grown cell, as (b1, b2) of its triangle.
std::array<glm::dvec2, 3> grown_corners(const PruneCell& cell);

// Pushes a node's children in order (the last is visited first; accel/tree_walk.hpp).
inline void push_children(const PruneNode& node, std::vector<std::uint32_t>& stack) {
    for (std::uint32_t c = node.first_child; c < node.first_child + node.child_count; ++c) stack.push_back(c);
}

struct PruneHierarchy {
    HierarchyKind kind = HierarchyKind::Bvh;
    std::vector<PruneNode> nodes;                 // nodes[0] is the root
    // Per triangle, its leaf, or for a split triangle the root of its cells; kInvalidIndex for triangles
    // not in it (degenerate).
    std::vector<std::uint32_t> leaf_of_triangle;
    std::vector<PruneCell> cells;

    // What visibility proofs are kept for: each triangle (0 .. triangles − 1) and each cell after them.
    std::size_t receiver_count() const { return leaf_of_triangle.size() + cells.size(); }
    std::uint32_t cell_receiver(std::uint32_t cell) const {
        return static_cast<std::uint32_t>(leaf_of_triangle.size()) + cell;
    }

    std::size_t memory_bytes() const {
        return nodes.capacity() * sizeof(PruneNode) + leaf_of_triangle.capacity() * sizeof(std::uint32_t) +
               cells.capacity() * sizeof(PruneCell);
    }
};

// The deepest cell level (4⁴ = 256 cells of a triangle at most).
inline constexpr std::uint32_t kMaxCellLevel = 4;

// Requires the mesh's BVH (ensure_built). The BVH kind shares the BVH's topology. Triangles larger than
// 1/256 of the mesh's diagonal are split into cells, each level halving the edges while they stay above
// that size, up to kMaxCellLevel, with at most `cell_budget` cell nodes over the mesh (fewer levels
// everywhere until they fit; 0: no cells).
PruneHierarchy build_prune_hierarchy(const Mesh& mesh, const HierarchyOptions& options, std::size_t cell_budget = 0);

// The leaf of a point on triangle `triangle` at barycentric coordinates (1 − b1 − b2, b1, b2) = `lambda`
// (computed from the pixel's position): the triangle's leaf, or the cell of its cells that holds the
// point. `tolerance` bounds, per coordinate, how far the coordinates of the hit that the pixel shades
// (its shading normal's) and of the exact surface point may lie from `lambda`; kInvalidIndex when the
// cell found does not hold them all once grown (the pixel then has no leaf: it shades in full).
std::uint32_t locate_leaf(const PruneHierarchy& h, std::uint32_t triangle, const glm::dvec3& lambda, double tolerance);


}  // namespace celbound
