// The pruning hierarchy of a mesh: nodes with a box, a normal cone and the material slots under them,
// built either from the mesh's BVH (same topology) or as an octree. Object space; the prune pass takes
// nodes into world space per instance.
#pragma once

#include "celbound/cone.hpp"
#include "celbound/mesh.hpp"
#include "celbound/settings.hpp"

#include <cstdint>
#include <vector>

namespace celbound {

struct PruneNode {
    Bounds3 box;
    NormalCone cone;  // holds every shading normal of the node's triangles (see build notes)
    // The largest angle between a triangle's face normal and the shading normals it interpolates: bounds
    // whether the renderer's "turn the shading normal to the face's side" rule can trigger.
    float normal_deviation = 0.0f;
    std::uint64_t slot_mask = 0;  // material slots 0..63 under the node
    bool high_slots = false;      // some slot >= 64 lies under the node
    std::uint32_t parent = kInvalidIndex;
    std::uint32_t first_child = 0;  // children are contiguous
    std::uint32_t child_count = 0;  // 0: leaf
    bool is_leaf() const { return child_count == 0; }
};

// Pushes a node's children in order (the last is visited first; accel/tree_walk.hpp).
inline void push_children(const PruneNode& node, std::vector<std::uint32_t>& stack) {
    for (std::uint32_t c = node.first_child; c < node.first_child + node.child_count; ++c) stack.push_back(c);
}

struct PruneHierarchy {
    HierarchyKind kind = HierarchyKind::Bvh;
    std::vector<PruneNode> nodes;                 // nodes[0] is the root
    std::vector<std::uint32_t> leaf_of_triangle;  // kInvalidIndex for triangles not in it (degenerate)

    std::size_t memory_bytes() const {
        return nodes.capacity() * sizeof(PruneNode) + leaf_of_triangle.capacity() * sizeof(std::uint32_t);
    }
};

// Requires the mesh's BVH (ensure_built). The BVH kind shares the BVH's topology.
PruneHierarchy build_prune_hierarchy(const Mesh& mesh, const HierarchyOptions& options);


}  // namespace celbound
