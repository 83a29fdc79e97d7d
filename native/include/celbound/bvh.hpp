// A bounding volume hierarchy as a flat node array plus a primitive index array (madmann91/bvh style).
// The builder (binned SAH) also makes the four-wide view single rays walk (wide_bvh.hpp; the walks are in
// src/accel/wide_traversal.hpp and take the leaf test as a callback; packets walk the binary nodes, packet.hpp).
#pragma once

#include "celbound/cone.hpp"
#include "celbound/geometry.hpp"
#include "celbound/wide_bvh.hpp"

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
    std::vector<WideNode> wide;  // the same tree four-wide, for single-ray traversal (wide_bvh.hpp)

    std::size_t memory_bytes() const {
        return nodes.capacity() * sizeof(BvhNode) + primitives.capacity() * sizeof(std::uint32_t) +
               wide.capacity() * sizeof(WideNode);
    }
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

// Nodes of a BVH of `n` primitives never exceed 2n - 1, and the builder splits at most to depth 60 (see
// bvh.cpp), which sizes the walks' stacks (packet_kernel.inl, wide_traversal.hpp).
inline constexpr int kMaxBvhDepth = 60;

}  // namespace celbound
