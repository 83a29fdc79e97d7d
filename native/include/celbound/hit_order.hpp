// The closest-hit rule: which of the triangles a ray meets is "the" closest hit, decided so that the answer
// does not depend on the order in which a traversal visits leaves. Single rays (Scene::closest_hit) and ray
// packets (packet.hpp) visit leaves in different orders and must still agree bit for bit.
//
// Each hit is ranked by (bound, t, instance, triangle), lexicographically, smallest first:
//   t        the watertight triangle test's distance;
//   bound    max(t, entry), where `entry` is the larger of the entry distances (intersect_box) of the ray
//            into the top-level leaf that holds the instance and into the mesh leaf that holds the triangle.
// Usually entry <= t and bound == t; rounding can put a hit a few ulps before its box (a triangle on the
// box's entry face), and triangles sharing an edge can report equal t: the rest of the rank breaks ties.
//
// Traversals cull a node when the ray misses its box within the ray's own (t_min, t_max) (a property of the
// ray and the box alone), or when its entry distance exceeds the bound of the best hit found so far.
// Why that is order-independent: with inverse directions finite and non-zero (safe_reciprocal; only
// flushing denormals to zero could make one 0) no slab distance is NaN, and as rounding is monotone a box's
// computed entry distance only grows from a node to its children: every ancestor of the best-ranked hit g
// has entry <= entry(g) <= bound(g) <= bound(best so far), whatever was found first. So no ancestor of g is
// ever culled by the bound, g is always tested, and then nothing else outranks it.
#pragma once

#include "celbound/geometry.hpp"

#include <algorithm>
#include <cstdint>

namespace celbound {

struct HitRank {
    float bound = kInfinity;
    float t = kInfinity;
    std::uint32_t instance = kInvalidIndex;
    std::uint32_t triangle = kInvalidIndex;
};

// The rank bound of a hit at distance t found in leaves entered at `leaf_entry` (see above).
inline float rank_bound(float t, float leaf_entry) { return std::max(t, leaf_entry); }

// True when hit a outranks hit b (a is closer). A default HitRank (no hit) is outranked by every hit.
inline bool outranks(const HitRank& a, const HitRank& b) {
    if (a.bound != b.bound) return a.bound < b.bound;
    if (a.t != b.t) return a.t < b.t;
    if (a.instance != b.instance) return a.instance < b.instance;
    return a.triangle < b.triangle;
}

}  // namespace celbound
