// One depth-first, top-down walk for the plain queries over a tree — a Bvh, or a pruning hierarchy —
// each passing its own node test: frustum culling (render/visibility_stage.cpp), the distance to geometry
// (shade/shade.cpp), the prune pass's pruned-leaf fill and its proofs' triangle gathering (prune/prune.cpp).
// The closest- and any-hit queries keep their fast paths: the four-wide walk (wide_traversal.hpp) and the
// packet kernels (scene/packet.hpp).
#pragma once

#include "celbound/bvh.hpp"

#include <cstdint>
#include <vector>

namespace celbound {

// Pushes a BVH node's two children (the second is visited first).
inline void push_children(const BvhNode& node, std::vector<std::uint32_t>& stack) {
    stack.push_back(node.first);
    stack.push_back(node.first + 1);
}

// Walks `nodes` from `root`. A node that `enter(index, node)` refuses is skipped with its subtree; each
// entered leaf goes to `leaf(index, node)`, which returns true to stop the walk; an entered inner node's
// children are pushed by push_children(node, stack), found for the node's type. Returns whether a leaf
// stopped the walk. `stack` is scratch, reused across walks.
template <class Node, class EnterFn, class LeafFn>
bool walk_top_down(const std::vector<Node>& nodes, std::uint32_t root, std::vector<std::uint32_t>& stack,
                   EnterFn&& enter, LeafFn&& leaf) {
    stack.assign(1, root);
    while (!stack.empty()) {
        const std::uint32_t index = stack.back();
        stack.pop_back();
        const Node& node = nodes[index];
        if (!enter(index, node)) continue;
        if (node.is_leaf()) {
            if (leaf(index, node)) return true;
            continue;
        }
        push_children(node, stack);
    }
    return false;
}

}  // namespace celbound
