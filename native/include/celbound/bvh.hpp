// A bounding volume hierarchy as a flat node array plus a primitive index array (madmann91/bvh style).
// The builder (binned SAH) and the traversal are separate: traversal takes the leaf test as a callback.
#pragma once

#include "celbound/cone.hpp"
#include "celbound/geometry.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace celbound {

// 32 bytes. An interior node (count == 0) has its two children at `first` and `first + 1`; a leaf holds
// primitives `primitives[first .. first + count)`.
struct BvhNode {
    Bounds3 box;
    std::uint32_t first = 0;
    std::uint32_t count = 0;
    bool is_leaf() const { return count != 0; }
};

struct Bvh {
    std::vector<BvhNode> nodes;  // nodes[0] is the root; empty when there are no primitives
    std::vector<std::uint32_t> primitives;
};

struct BvhBuildOptions {
    int bin_count = 16;
    std::uint32_t max_leaf_size = 8;
    float traversal_cost = 1.0f;    // relative to one primitive test
    float intersection_cost = 1.0f;
    // > 0: the split cost also charges each child for the spread of its normals, A·N·(1 + w·θ/π), which
    // biases splits towards children of narrow normal cones (and so narrow lighting intervals).
    float cone_weight = 0.0f;
};

// Builds over the primitives' boxes (all must be non-empty and finite). Splits by the binned surface area
// heuristic on centroids; a node becomes a leaf when no split beats testing all its primitives.
// With options.cone_weight > 0, `primitive_cones` (one per primitive) feeds the cone term of the cost.
Bvh build_bvh(std::span<const Bounds3> primitive_boxes, const BvhBuildOptions& options = {},
              std::span<const NormalCone> primitive_cones = {});

// Slab test of a box against a ray given as origin and reciprocal direction; returns the entry distance
// or +inf for a miss of the range (t_min, t_max).
inline float intersect_box(const Bounds3& box, const vec3& origin, const vec3& inv_dir, float t_min, float t_max) {
    const vec3 t0 = (box.lo - origin) * inv_dir;
    const vec3 t1 = (box.hi - origin) * inv_dir;
    const vec3 near = glm::min(t0, t1);
    const vec3 far = glm::max(t0, t1);
    const float enter = std::max(std::max(near.x, near.y), std::max(near.z, t_min));
    // Robust slab test (Ize 2013): widen the exit distance by 2 ulps so rounding never loses a hit.
    const float exit = std::min(std::min(far.x, far.y), std::min(far.z, t_max)) * 1.0000004f;
    return enter <= exit ? enter : kInfinity;
}

// Visits the leaves a ray meets, nearer child first. `leaf_fn(node_index, node)` tests the leaf's
// primitives, may lower `t_max` (closest hit) and returns true to stop the traversal (any hit).
template <class LeafFn>
void traverse_bvh(const Bvh& bvh, const vec3& origin, const vec3& direction, float t_min, float& t_max,
                  LeafFn&& leaf_fn) {
    if (bvh.nodes.empty()) return;
    const vec3 inv_dir = safe_reciprocal(direction);
    struct Entry {
        std::uint32_t node;
        float t_enter;
    };
    Entry stack[64];
    int top = 0;
    std::uint32_t index = 0;
    if (intersect_box(bvh.nodes[0].box, origin, inv_dir, t_min, t_max) == kInfinity) return;
    for (;;) {
        const BvhNode& node = bvh.nodes[index];
        if (node.is_leaf()) {
            if (leaf_fn(index, node)) return;
        } else {
            const std::uint32_t left = node.first;
            const std::uint32_t right = node.first + 1;
            const float t_left = intersect_box(bvh.nodes[left].box, origin, inv_dir, t_min, t_max);
            const float t_right = intersect_box(bvh.nodes[right].box, origin, inv_dir, t_min, t_max);
            const bool hit_left = t_left != kInfinity;
            const bool hit_right = t_right != kInfinity;
            if (hit_left && hit_right) {
                const bool left_first = t_left <= t_right;
                stack[top++] = left_first ? Entry{right, t_right} : Entry{left, t_left};
                index = left_first ? left : right;
                continue;
            }
            if (hit_left || hit_right) {
                index = hit_left ? left : right;
                continue;
            }
        }
        // Pop, skipping nodes whose entry lies beyond a hit found since they were pushed.
        for (;;) {
            if (top == 0) return;
            const Entry e = stack[--top];
            if (e.t_enter <= t_max) {
                index = e.node;
                break;
            }
        }
    }
}

// The closest-hit traversal (the rule is in hit_order.hpp). A node is entered when the ray meets its box
// within the ray's own range (t_min, t_max), a property of ray and box alone, and its entry distance is at
// most `bound`, the rank bound of the best hit so far, which `leaf_fn` may lower (it reads it through the
// reference). `leaf_fn(node_index, node, entry)` gets the leaf's entry distance. Nearer child first.
template <class LeafFn>
void traverse_bvh_closest(const Bvh& bvh, const vec3& origin, const vec3& inv_dir, float t_min, float t_max,
                          const float& bound, LeafFn&& leaf_fn) {
    if (bvh.nodes.empty()) return;
    struct Entry {
        std::uint32_t node;
        float t_enter;
    };
    Entry stack[64];
    int top = 0;
    std::uint32_t index = 0;
    float index_enter = intersect_box(bvh.nodes[0].box, origin, inv_dir, t_min, t_max);
    if (index_enter == kInfinity || !(index_enter <= bound)) return;
    for (;;) {
        const BvhNode& node = bvh.nodes[index];
        if (node.is_leaf()) {
            leaf_fn(index, node, index_enter);
        } else {
            const std::uint32_t left = node.first;
            const std::uint32_t right = node.first + 1;
            const float t_left = intersect_box(bvh.nodes[left].box, origin, inv_dir, t_min, t_max);
            const float t_right = intersect_box(bvh.nodes[right].box, origin, inv_dir, t_min, t_max);
            const bool hit_left = t_left != kInfinity && t_left <= bound;
            const bool hit_right = t_right != kInfinity && t_right <= bound;
            if (hit_left && hit_right) {
                const bool left_first = t_left <= t_right;
                stack[top++] = left_first ? Entry{right, t_right} : Entry{left, t_left};
                index = left_first ? left : right;
                index_enter = left_first ? t_left : t_right;
                continue;
            }
            if (hit_left || hit_right) {
                index = hit_left ? left : right;
                index_enter = hit_left ? t_left : t_right;
                continue;
            }
        }
        // Pop, skipping nodes entered beyond the bound of a hit found since they were pushed.
        for (;;) {
            if (top == 0) return;
            const Entry e = stack[--top];
            if (e.t_enter <= bound) {
                index = e.node;
                index_enter = e.t_enter;
                break;
            }
        }
    }
}

// Nodes of a BVH of `n` primitives never exceed 2n - 1, and its depth stays under the stack size because
// the builder splits at most to depth 60 (see bvh.cpp).
inline constexpr int kMaxBvhDepth = 60;

}  // namespace celbound
