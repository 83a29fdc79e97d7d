// A four-wide view of a binary BVH, for single rays: each node holds up to four children's boxes as arrays,
// which one SIMD box test checks together (src/accel/wide_traversal.hpp). A child is another wide node or a leaf
// of the binary BVH, named by its index there; the boxes are the binary nodes' own. So a walk of the wide
// nodes meets the same leaves at the same entry distances as a walk of the binary ones, and a hit names the
// same leaf.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace celbound {

struct BvhNode;

// A child that is a binary leaf: kWideLeaf | its index among the binary nodes.
inline constexpr std::uint32_t kWideLeaf = 0x80000000u;

struct alignas(64) WideNode {
    float lo[3][4];  // children's boxes by axis: lo[axis][child]
    float hi[3][4];
    std::uint32_t child[4];  // a wide node's index, or kWideLeaf | a binary leaf's index
    std::uint32_t count = 0;  // children in use, 1 to 4 (the first `count` slots)
};

// The wide nodes of a binary BVH's nodes (empty for none): the root's children, then theirs, each wide
// node opening the binary node of the largest surface area among its children until there are four.
// wide[0] is the root; a binary BVH whose root is a leaf gets one wide node with that leaf as child.
std::vector<WideNode> collapse_to_wide(std::span<const BvhNode> nodes);

}  // namespace celbound
