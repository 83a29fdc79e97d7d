// Single-ray walks of a BVH's wide view (wide_bvh.hpp): the four children of a node are box-tested at once,
// SIMD-wide, with intersect_box's operations in order, so each child gets exactly the entry distance (and
// the hit or miss) that intersect_box gives it. A ray meets a leaf only if it meets every ancestor (a
// child's box lies inside its parent's, so its entry distance is no smaller and its exit no larger), so
// the walks visit exactly the leaves whose own box test passes: the closest-hit walk those entered at most
// at the rank bound of the best hit so far (hit_order.hpp), the any-hit walk all of them until one has a
// hit. Leaves are the binary BVH's, named by their index there.
// A private header of the library (the lanes of simd_lanes.hpp, baseline instruction set).
#pragma once

#include "celbound/bvh.hpp"

#include "base/simd_lanes.hpp"

#include <bit>
#include <cstdint>

namespace celbound {

namespace wide_detail {

using V = lanes::Baseline;
static_assert(V::width == 4);

// The ray, splatted across the four lanes once per walk.
struct WideRay {
    V::F o[3], inv[3], t_min, t_max;

    WideRay(const vec3& origin, const vec3& inv_dir, float t_min_, float t_max_) {
        for (int a = 0; a < 3; ++a) {
            o[a] = V::splat(origin[a]);
            inv[a] = V::splat(inv_dir[a]);
        }
        t_min = V::splat(t_min_);
        t_max = V::splat(t_max_);
    }
};

// intersect_box of the ray against each child of `node`: the entry distances, and the bits of the children
// (of the first node.count) that the ray meets within its range at an entry of at most `bound`.
inline unsigned children_met(const WideNode& node, const WideRay& r, float bound, float* entry) {
    V::F near[3], far[3];
    for (int a = 0; a < 3; ++a) {
        const V::F t0 = V::mul(V::sub(V::load(node.lo[a]), r.o[a]), r.inv[a]);
        const V::F t1 = V::mul(V::sub(V::load(node.hi[a]), r.o[a]), r.inv[a]);
        near[a] = V::glm_min(t0, t1);
        far[a] = V::glm_max(t0, t1);
    }
    const V::F enter = V::std_max(V::std_max(near[0], near[1]), V::std_max(near[2], r.t_min));
    const V::F exit =
        V::mul(V::std_min(V::std_min(far[0], far[1]), V::std_min(far[2], r.t_max)), V::splat(1.0000004f));
    V::store(entry, enter);
    // intersect_box returns enter where enter <= exit, else +inf, which callers read as a miss.
    const V::M met = V::both(V::le(enter, exit), V::lt(enter, V::splat(kInfinity)));
    return V::bits(V::both(met, V::le(enter, V::splat(bound)))) & ((1u << node.count) - 1u);
}

struct Entry {
    std::uint32_t child;  // a wide node, or kWideLeaf | a binary leaf
    float enter;
};

// Interior binary nodes lie at depths below kMaxBvhDepth, so a path crosses at most kMaxBvhDepth wide
// nodes, each of which pushes at most three children.
inline constexpr int kWideStack = 3 * kMaxBvhDepth + 4;

// Pushes the met children nearest last (so popped first) except the nearest, which it returns.
inline Entry push_children(const WideNode& node, unsigned met, const float* entry, Entry* stack, int& top) {
    if ((met & (met - 1)) == 0) {  // one child: nothing to order
        const int i = std::countr_zero(met);
        return Entry{node.child[i], entry[i]};
    }
    Entry hit[4];
    int n = 0;
    for (unsigned m = met; m != 0; m &= m - 1) {
        const int i = std::countr_zero(m);
        Entry e{node.child[i], entry[i]};
        int k = n++;
        for (; k > 0 && hit[k - 1].enter < e.enter; --k) hit[k] = hit[k - 1];  // descending entry
        hit[k] = e;
    }
    for (int k = 0; k + 1 < n; ++k) stack[top++] = hit[k];
    return hit[n - 1];
}

}  // namespace wide_detail

// Walks the leaves the ray meets within (t_min, t_max) at an entry distance of at most `bound`, which
// leaf_fn may lower (it is read through the reference), nearer first: leaf_fn(binary_node_index, node,
// entry) returns true to stop. The closest-hit walk passes the rank bound of its best hit (hit_order.hpp),
// the any-hit walk +inf and stops at the first leaf with a hit.
template <class LeafFn>
void traverse_wide(const Bvh& bvh, const vec3& origin, const vec3& inv_dir, float t_min, float t_max,
                   const float& bound, LeafFn&& leaf_fn) {
    using namespace wide_detail;
    if (bvh.wide.empty()) return;
    const WideRay ray(origin, inv_dir, t_min, t_max);
    alignas(16) float entry[4];
    Entry stack[kWideStack];
    int top = 0;
    Entry current{0, 0.0f};
    for (;;) {
        if (current.child & kWideLeaf) {
            const std::uint32_t index = current.child & ~kWideLeaf;
            if (leaf_fn(index, bvh.nodes[index], current.enter)) return;
        } else {
            const WideNode& node = bvh.wide[current.child];
            const unsigned met = children_met(node, ray, bound, entry);
            if (met != 0) {
                current = push_children(node, met, entry, stack, top);
                continue;
            }
        }
        // Pop, skipping nodes entered beyond the bound of a hit found since they were pushed.
        for (;;) {
            if (top == 0) return;
            current = stack[--top];
            if (current.enter <= bound) break;
        }
    }
}

}  // namespace celbound
