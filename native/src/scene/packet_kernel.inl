// Longer than 400 lines: one kernel template (the closest and occlusion walks over both BVH levels) whose
// lanes repeat the scalar walk operation for operation; it may include nothing, so it cannot be split.
// The packet traversal, written once over a lane type V (simd_lanes.hpp). packet.cpp includes this file in
// one namespace per instruction set, with `V` and the shared types of packet.cpp (Lanes, Shear, Packet,
// LaneBounds) declared before; it must include nothing itself (a header pulled in here would be compiled
// for that instruction set, and its inline functions could replace the baseline ones at link time).
//
// Why every lane ends with exactly Scene::closest_hit's hit (hit_order.hpp):
// - A leaf's triangles are tested for a lane only where box_lanes finds that the lane meets the leaf's box
//   within its own (t_min, t_max), computed as intersect_box computes it (box_group repeats its operations).
//   Interior nodes pass on lane ranges, a superset of the lanes that meet them (lane_range, misses_all):
//   with finite inverse directions a box's entry distance only grows and its exit only shrinks from a node
//   to its children, so a lane that meets a leaf meets every ancestor of it, as in the single-ray walk.
// - A node is dropped for a lane only when the lane misses it or enters it beyond the lane's best rank
//   bound, which the rule allows in any order.
// - Triangle tests repeat intersect_triangle's operations lane by lane (or call it), hits are ranked by the
//   same rule, and objects' rays are made by to_object_space's operations.
// Any-hit (occlusion) traces walk the same way with every bound at +inf: a lane meets exactly the leaves
// whose boxes Scene::any_hit's walk meets, so it is occluded exactly when any_hit says so; an occluded lane
// is settled and leaves the packet.
// Transparent surfaces: in instances with alpha (alpha_scene set) a hit is dropped where hit_lets_through
// says so (scene/alpha.hpp), a function of the lane's (instance, triangle, b1, b2) alone, as in the
// single-ray walks.

constexpr int kWidth = V::width;
constexpr std::uint64_t kGroupBits = (std::uint64_t{1} << kWidth) - 1;

// Calls group(g, active) for each lane group g that holds lanes of `mask`, in order; bit i of `active` is
// lane g * kWidth + i of the mask.
template <class GroupFn>
inline void for_each_group(std::uint64_t mask, GroupFn&& group) {
    for (std::uint64_t m = mask; m != 0;) {
        const int g = std::countr_zero(m) / kWidth;
        m &= ~(kGroupBits << (g * kWidth));
        group(g, static_cast<unsigned>((mask >> (g * kWidth)) & kGroupBits));
    }
}

// The box test of the lanes of group g: intersect_box(box, origin, inv_dir, t_min, t_max) per lane, and
// entry <= bound. Stores the entry distances (valid where the bit is set) and returns the lanes' bits.
inline unsigned box_group(const Bounds3& box, const Lanes& r, const float* bound, int g, float* entry) {
    const int o = g * kWidth;
    const typename V::F ox = V::load(r.ox + o), oy = V::load(r.oy + o), oz = V::load(r.oz + o);
    const typename V::F ix = V::load(r.ix + o), iy = V::load(r.iy + o), iz = V::load(r.iz + o);
    // t0 = (box.lo - origin) * inv_dir, t1 = (box.hi - origin) * inv_dir, component by component.
    const typename V::F t0x = V::mul(V::sub(V::splat(box.lo.x), ox), ix);
    const typename V::F t0y = V::mul(V::sub(V::splat(box.lo.y), oy), iy);
    const typename V::F t0z = V::mul(V::sub(V::splat(box.lo.z), oz), iz);
    const typename V::F t1x = V::mul(V::sub(V::splat(box.hi.x), ox), ix);
    const typename V::F t1y = V::mul(V::sub(V::splat(box.hi.y), oy), iy);
    const typename V::F t1z = V::mul(V::sub(V::splat(box.hi.z), oz), iz);
    // near = glm::min(t0, t1), far = glm::max(t0, t1).
    const typename V::F nx = V::glm_min(t0x, t1x), ny = V::glm_min(t0y, t1y), nz = V::glm_min(t0z, t1z);
    const typename V::F fx = V::glm_max(t0x, t1x), fy = V::glm_max(t0y, t1y), fz = V::glm_max(t0z, t1z);
    // enter = max(max(near.x, near.y), max(near.z, t_min)); exit = min(min(far.x, far.y), min(far.z, t_max)) * w.
    const typename V::F enter = V::std_max(V::std_max(nx, ny), V::std_max(nz, V::load(r.t_min + o)));
    const typename V::F exit =
        V::mul(V::std_min(V::std_min(fx, fy), V::std_min(fz, V::load(r.t_max + o))), V::splat(1.0000004f));
    V::store(entry + o, enter);
    // intersect_box returns enter where enter <= exit, else +inf, which callers read as a miss.
    const typename V::M met = V::both(V::le(enter, exit), V::lt(enter, V::splat(kInfinity)));
    return V::bits(V::both(met, V::le(enter, V::load(bound + o))));
}

// The box test of every group with lanes in `mask`; returns the lanes that pass.
inline std::uint64_t box_lanes(const Bounds3& box, const Lanes& r, const float* bound, std::uint64_t mask,
                               float* entry) {
    std::uint64_t result = 0;
    for_each_group(mask, [&](int g, unsigned active) {
        result |= std::uint64_t{box_group(box, r, bound, g, entry) & active} << (g * kWidth);
    });
    return result;
}

// Bounds over lanes of what box_group reads, for a test of all lanes at once (misses_all). Covers every lane
// of the groups in `mask`.
inline LaneBounds lane_bounds(const Lanes& r, std::uint64_t mask) {
    using F = typename V::F;
    const F inf = V::splat(kInfinity), ninf = V::splat(-kInfinity);
    F o_lo[3] = {inf, inf, inf}, o_hi[3] = {ninf, ninf, ninf}, i_lo[3] = {inf, inf, inf}, i_hi[3] = {ninf, ninf, ninf};
    F t_min_lo = inf, t_max_hi = ninf;
    unsigned zero_inverse = 0;
    const float* origin[3] = {r.ox, r.oy, r.oz};
    const float* inverse[3] = {r.ix, r.iy, r.iz};
    for_each_group(mask, [&](int g, unsigned) {
        const int o = g * kWidth;
        for (int a = 0; a < 3; ++a) {
            const F org = V::load(origin[a] + o), inv = V::load(inverse[a] + o);
            o_lo[a] = V::std_min(o_lo[a], org);
            o_hi[a] = V::std_max(o_hi[a], org);
            i_lo[a] = V::std_min(i_lo[a], inv);
            i_hi[a] = V::std_max(i_hi[a], inv);
            zero_inverse |= V::bits(V::eq(inv, V::splat(0.0f)));
        }
        t_min_lo = V::std_min(t_min_lo, V::load(r.t_min + o));
        t_max_hi = V::std_max(t_max_hi, V::load(r.t_max + o));
    });
    alignas(64) float lanes[6][kWidth];
    LaneBounds b;
    auto reduce = [&lanes](int row, F value, bool low) {
        V::store(lanes[row], value);
        float x = lanes[row][0];
        for (int i = 1; i < kWidth; ++i) x = low ? std::min(x, lanes[row][i]) : std::max(x, lanes[row][i]);
        return x;
    };
    for (int a = 0; a < 3; ++a) {
        b.o_lo[a] = reduce(0, o_lo[a], true);
        b.o_hi[a] = reduce(1, o_hi[a], false);
        b.i_lo[a] = reduce(2, i_lo[a], true);
        b.i_hi[a] = reduce(3, i_hi[a], false);
    }
    b.t_min_lo = reduce(4, t_min_lo, true);
    b.t_max_hi = reduce(5, t_max_hi, false);
    // An inverse direction of 0 (a huge component with denormals flushed) could make a bound's product NaN.
    b.usable = zero_inverse == 0;
    return b;
}

// True when no lane covered by `b` meets the box within its range and at most at `bound_max`, proven by
// interval arithmetic on box_group's own operations: rounding is monotone, so the extreme values of
// (plane - origin) * inverse over the lanes' intervals bound every lane's computed value (bilinear in the
// two, so the extremes lie at the corners). False means "maybe", never "no".
inline bool misses_all(const Bounds3& box, const LaneBounds& b, float bound_max) {
    if (!b.usable) return false;
    float enter = b.t_min_lo, exit = b.t_max_hi;
    for (int a = 0; a < 3; ++a) {
        float lo[2], hi[2];
        const float plane[2] = {box.lo[a], box.hi[a]};
        for (int k = 0; k < 2; ++k) {
            const float d_lo = plane[k] - b.o_hi[a], d_hi = plane[k] - b.o_lo[a];
            const float p0 = d_lo * b.i_lo[a], p1 = d_lo * b.i_hi[a], p2 = d_hi * b.i_lo[a], p3 = d_hi * b.i_hi[a];
            lo[k] = std::min(std::min(p0, p1), std::min(p2, p3));
            hi[k] = std::max(std::max(p0, p1), std::max(p2, p3));
        }
        enter = std::max(enter, std::min(lo[0], lo[1]));  // below every lane's near distance
        exit = std::min(exit, std::max(hi[0], hi[1]));    // above every lane's far distance
    }
    return enter > exit * 1.0000004f || enter > bound_max;
}

// The largest bound of the groups of `mask` (no lane there can accept a node entered beyond it).
inline float bound_max_of(const Packet& p, std::uint64_t mask) {
    float m = -kInfinity;
    for_each_group(mask, [&](int g, unsigned) { m = std::max(m, p.group_bound[g]); });
    return m;
}

// The lanes of `mask` from the first one that meets the box within its range and at most at its bound (a
// superset of the lanes that do: the lanes after it are not tested). Tests the groups up to that lane's, and
// so mostly one; returns 0 when no lane meets the box, and the first lane's entry distance in `first_entry`.
inline std::uint64_t lane_range(const Bounds3& box, const Lanes& r, const LaneBounds& bounds, const Packet& p,
                                std::uint64_t mask, float* scratch, float& first_entry) {
    const float* bound = p.bound;
    for (std::uint64_t m = mask; m != 0;) {
        const int g = std::countr_zero(m) / kWidth;
        const int o = g * kWidth;
        const unsigned bits = box_group(box, r, bound, g, scratch) & static_cast<unsigned>((mask >> o) & kGroupBits);
        if (bits != 0) {
            const int first = o + std::countr_zero(bits);
            first_entry = scratch[first];
            return mask & ~((std::uint64_t{1} << first) - 1);
        }
        // The first group missed: most likely the whole packet does, which one test of all lanes can prove.
        if (m == mask && misses_all(box, bounds, bound_max_of(p, mask))) return 0;
        m &= ~(kGroupBits << o);
    }
    return 0;
}

// Visits the leaves of `bvh` that the lanes of `mask` reach, calling leaf(node_index, node, lanes, entry)
// with the lanes that met the leaf and their entry distances. Interior nodes are tested by lane ranges
// (lane_range): a lane may go on below a node it misses. That is safe because a box's entry distance only
// grows and its exit only shrinks from a node to its children (hit_order.hpp): a lane that misses a node,
// or enters it beyond its bound, does so at every leaf below it, and leaves are tested lane by lane.
// `bound` may fall during the walk (leaf lowers it); it is re-read at every box test.
template <class Leaf>
void traverse_packet(const Bvh& bvh, const Lanes& r, const LaneBounds& bounds, const Packet& p, std::uint64_t mask,
                     Leaf& leaf) {
    if (bvh.nodes.empty() || mask == 0) return;
    const float* bound = p.bound;
    alignas(64) float entry[kMaxPacketRays];
    struct Entry {
        std::uint64_t mask;
        std::uint32_t node;
    };
    Entry stack[kMaxBvhDepth + 4];
    int top = 0;
    std::uint32_t index = 0;
    for (;;) {
        mask &= ~p.settled;  // lanes an any-hit trace has answered leave the packet
        const BvhNode& node = bvh.nodes[index];
        if (mask != 0 && !node.is_leaf()) {
            float entry_left = 0.0f, entry_right = 0.0f;
            const std::uint64_t ml = lane_range(bvh.nodes[node.first].box, r, bounds, p, mask, entry, entry_left);
            const std::uint64_t mr = lane_range(bvh.nodes[node.first + 1].box, r, bounds, p, mask, entry, entry_right);
            if (ml != 0 && mr != 0) {
                const bool left_first = entry_left <= entry_right;
                stack[top++] = left_first ? Entry{mr, node.first + 1} : Entry{ml, node.first};
                index = left_first ? node.first : node.first + 1;
                mask = left_first ? ml : mr;
                continue;
            }
            if (ml != 0 || mr != 0) {
                index = ml != 0 ? node.first : node.first + 1;
                mask = ml != 0 ? ml : mr;
                continue;
            }
        } else if (mask != 0) {
            const std::uint64_t lanes = box_lanes(node.box, r, bound, mask, entry);
            if (lanes != 0) leaf(index, node, lanes, static_cast<const float*>(entry));
        }
        if (top == 0) return;
        --top;
        index = stack[top].node;
        mask = stack[top].mask;
    }
}

// The rays of lane group g in the current instance's object space, loaded for triangle tests: origin and
// make_watertight_ray's shear on the axes (kx, ky, kz) that every active lane of the group shares.
struct GroupRays {
    typename V::F okx, oky, okz, sx, sy, sz, t_min, t_max;
    int kx, ky, kz;
};

inline GroupRays group_rays(const Packet& p, int g, int code) {
    const Lanes& r = p.object;
    const int o = g * kWidth;
    GroupRays q;
    q.kx = code & 3;
    q.ky = (code >> 2) & 3;
    q.kz = (code >> 4) & 3;
    const float* origin[3] = {r.ox + o, r.oy + o, r.oz + o};
    q.okx = V::load(origin[q.kx]);
    q.oky = V::load(origin[q.ky]);
    q.okz = V::load(origin[q.kz]);
    q.sx = V::load(p.shear.sx + o);
    q.sy = V::load(p.shear.sy + o);
    q.sz = V::load(p.shear.sz + o);
    q.t_min = V::load(r.t_min + o);
    q.t_max = V::load(r.t_max + o);
    return q;
}

// One triangle against the lanes `active` of a group: intersect_triangle(wray, v0, v1, v2, t_min, t_max)
// lane by lane, its operations in order. `hits`: the lanes it reports a hit for, with t = t_scaled / det and
// the barycentric numerators v, w; `on_edge`: lanes whose edge function is exactly 0, which the scalar test
// decides in double (the caller calls it for those).
struct GroupHits {
    unsigned hits, on_edge;
    typename V::F t, v, w, inv_det;
};

inline GroupHits triangle_group(const GroupRays& r, const std::array<vec3, 3>& v, unsigned active) {
    using F = typename V::F;
    const F zero = V::splat(0.0f);
    // a = v0 - origin, b = v1 - origin, c = v2 - origin, then sheared onto the ray's z axis.
    const F akz = V::sub(V::splat(v[0][r.kz]), r.okz);
    const F bkz = V::sub(V::splat(v[1][r.kz]), r.okz);
    const F ckz = V::sub(V::splat(v[2][r.kz]), r.okz);
    const F ax = V::sub(V::sub(V::splat(v[0][r.kx]), r.okx), V::mul(r.sx, akz));
    const F ay = V::sub(V::sub(V::splat(v[0][r.ky]), r.oky), V::mul(r.sy, akz));
    const F bx = V::sub(V::sub(V::splat(v[1][r.kx]), r.okx), V::mul(r.sx, bkz));
    const F by = V::sub(V::sub(V::splat(v[1][r.ky]), r.oky), V::mul(r.sy, bkz));
    const F cx = V::sub(V::sub(V::splat(v[2][r.kx]), r.okx), V::mul(r.sx, ckz));
    const F cy = V::sub(V::sub(V::splat(v[2][r.ky]), r.oky), V::mul(r.sy, ckz));
    GroupHits h{};
    const F u = V::sub(V::mul(cx, by), V::mul(cy, bx));
    h.v = V::sub(V::mul(ax, cy), V::mul(ay, cx));
    h.w = V::sub(V::mul(bx, ay), V::mul(by, ax));
    h.on_edge = V::bits(V::either(V::either(V::eq(u, zero), V::eq(h.v, zero)), V::eq(h.w, zero))) & active;
    const typename V::M negative = V::either(V::either(V::lt(u, zero), V::lt(h.v, zero)), V::lt(h.w, zero));
    const typename V::M positive = V::either(V::either(V::gt(u, zero), V::gt(h.v, zero)), V::gt(h.w, zero));
    const F det = V::add(V::add(u, h.v), h.w);
    const unsigned outside = V::bits(V::either(V::both(negative, positive), V::eq(det, zero)));
    h.hits = active & ~h.on_edge & ~outside;
    if (h.hits == 0) return h;
    const F t_scaled =
        V::add(V::add(V::mul(u, V::mul(r.sz, akz)), V::mul(h.v, V::mul(r.sz, bkz))), V::mul(h.w, V::mul(r.sz, ckz)));
    h.inv_det = V::div(V::splat(1.0f), det);
    h.t = V::mul(t_scaled, h.inv_det);
    h.hits &= V::bits(V::both(V::gt(h.t, r.t_min), V::lt(h.t, r.t_max)));
    return h;
}

// Lane i's object-space direction (to_object_space's, as the scalar queries pass it to hit_lets_through).
inline vec3 object_direction(const Packet& p, int i) {
    return vec3(p.object.dx[i], p.object.dy[i], p.object.dz[i]);
}

// intersect_triangle for lane i of the packet's object-space rays, whose watertight form is `wray`: the
// scalar test, which decides hits on edges in double.
inline bool lane_hits(const Packet& p, int i, const WatertightRay& wray, const std::array<vec3, 3>& v, TriangleHit& th) {
    return intersect_triangle(wray, v[0], v[1], v[2], p.object.t_min[i], p.object.t_max[i], th);
}

// The largest bound of lane group g, after one of its lanes' bound changed.
inline void refresh_group_bound(Packet& p, int g) {
    float m = p.bound[g * kWidth];
    for (int lane = 1; lane < kWidth; ++lane) m = std::max(m, p.bound[g * kWidth + lane]);
    p.group_bound[g] = m;
}

// The triangles of a mesh leaf against the lanes of group g, SIMD-wide (triangle_group) where the group's
// lanes share the shear's axes, lane by lane with intersect_triangle where they do not.
struct MeshLeaf {
    Packet& p;
    const Mesh& mesh;
    std::uint32_t instance;
    const Scene* alpha_scene;  // the scene where the instance has transparent materials, else null

    // Ranks a hit of lane i against its best (hit_order.hpp).
    void rank(int i, float t, float b1, float b2, float leaf_entry, std::uint32_t k, std::uint32_t node_index) {
        const HitRank r{rank_bound(t, leaf_entry), t, instance, mesh.bvh.primitives[k]};
        Hit& hit = p.hits[i];
        if (!outranks(r, HitRank{p.bound[i], hit.t, hit.instance, hit.triangle})) return;
        if (alpha_scene && hit_lets_through(*alpha_scene, instance, r.triangle, b1, b2, object_direction(p, i),
                                            closest_query(p.kind)))
            return;
        p.bound[i] = r.bound;
        refresh_group_bound(p, i / kWidth);
        hit.t = t;
        hit.instance = instance;
        hit.triangle = r.triangle;
        hit.leaf = node_index;
        hit.b1 = b1;
        hit.b2 = b2;
    }

    void scalar_lane(int i, const BvhNode& node, float leaf_entry, std::uint32_t node_index) {
        const WatertightRay wray = p.shear.ray(p.object, i);
        for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
            const auto& v = mesh.leaf_vertices[k];
            TriangleHit th;
            if (lane_hits(p, i, wray, v, th)) rank(i, th.t, th.b1, th.b2, leaf_entry, k, node_index);
        }
    }

    void operator()(std::uint32_t node_index, const BvhNode& node, std::uint64_t lanes, const float* entry) {
        using F = typename V::F;
        for_each_group(lanes, [&](int g, unsigned active) {
            const int o = g * kWidth;
            const F leaf_entry = V::std_max(V::load(p.top_entry + o), V::load(entry + o));
            alignas(64) float entries[kWidth];
            V::store(entries, leaf_entry);
            const int code = p.shear.group_axes[g];
            if (code < 0) {  // lanes with different shear axes: one by one
                for (unsigned a = active; a != 0; a &= a - 1) {
                    const int lane = std::countr_zero(a);
                    scalar_lane(o + lane, node, entries[lane], node_index);
                }
                return;
            }
            const GroupRays r = group_rays(p, g, code);
            for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
                const auto& v = mesh.leaf_vertices[k];
                const GroupHits h = triangle_group(r, v, active);
                // Only a hit whose rank bound (max(t, leaf entry)) is at most the lane's best can outrank it.
                const unsigned candidates =
                    h.hits != 0 ? h.hits & V::bits(V::le(V::std_max(h.t, leaf_entry), V::load(p.bound + o))) : 0u;
                if (candidates != 0) {
                    alignas(64) float ts[kWidth], b1s[kWidth], b2s[kWidth];
                    V::store(ts, h.t);
                    V::store(b1s, V::mul(h.v, h.inv_det));
                    V::store(b2s, V::mul(h.w, h.inv_det));
                    for (unsigned c = candidates; c != 0; c &= c - 1) {
                        const int lane = std::countr_zero(c);
                        rank(o + lane, ts[lane], b1s[lane], b2s[lane], entries[lane], k, node_index);
                    }
                }
                for (unsigned e = h.on_edge; e != 0; e &= e - 1) {
                    const int lane = std::countr_zero(e);
                    const int i = o + lane;
                    TriangleHit th;
                    if (lane_hits(p, i, p.shear.ray(p.object, i), v, th))
                        rank(i, th.t, th.b1, th.b2, entries[lane], k, node_index);
                }
            }
        });
    }
};

// Any hit in a mesh leaf: a lane whose ray meets one of the leaf's triangles within its (t_min, t_max), as
// intersect_triangle decides, is settled (occluded) and leaves the packet: its bound becomes -inf, which no
// box test passes. Which triangle it meets does not matter, so the order of the tests does not either.
struct OcclusionLeaf {
    Packet& p;
    const Mesh& mesh;
    std::uint32_t instance;
    const Scene* alpha_scene;  // the scene where the instance has transparent materials, else null

    // Whether lane i's hit (b1, b2) of the triangle at leaf position k blocks it.
    bool blocks(int i, std::uint32_t k, float b1, float b2) const {
        return !alpha_scene || !hit_lets_through(*alpha_scene, instance, mesh.bvh.primitives[k], b1, b2,
                                                 object_direction(p, i), AlphaQuery::Shadow);
    }

    void settle(int g, unsigned lanes) {
        const int o = g * kWidth;
        p.settled |= std::uint64_t{lanes} << o;
        for (unsigned a = lanes; a != 0; a &= a - 1) p.bound[o + std::countr_zero(a)] = -kInfinity;
        refresh_group_bound(p, g);
    }

    void operator()(std::uint32_t, const BvhNode& node, std::uint64_t lanes, const float*) {
        for_each_group(lanes, [&](int g, unsigned active) {
            const int o = g * kWidth;
            const int code = p.shear.group_axes[g];
            if (code < 0) {  // lanes with different shear axes: one by one
                for (unsigned a = active; a != 0; a &= a - 1) {
                    const int i = o + std::countr_zero(a);
                    const WatertightRay wray = p.shear.ray(p.object, i);
                    for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
                        const auto& v = mesh.leaf_vertices[k];
                        TriangleHit th;
                        if (lane_hits(p, i, wray, v, th) && blocks(i, k, th.b1, th.b2)) {
                            settle(g, 1u << (i - o));
                            break;
                        }
                    }
                }
                return;
            }
            const GroupRays r = group_rays(p, g, code);
            for (std::uint32_t k = node.first; k < node.first + node.count && active != 0; ++k) {
                const auto& v = mesh.leaf_vertices[k];
                const GroupHits h = triangle_group(r, v, active);
                unsigned blocked = h.hits;
                if (alpha_scene && blocked != 0) {  // b1, b2 as MeshLeaf (and intersect_triangle) compute them
                    alignas(64) float b1s[kWidth], b2s[kWidth];
                    V::store(b1s, V::mul(h.v, h.inv_det));
                    V::store(b2s, V::mul(h.w, h.inv_det));
                    for (unsigned c = h.hits; c != 0; c &= c - 1) {
                        const int lane = std::countr_zero(c);
                        if (!blocks(o + lane, k, b1s[lane], b2s[lane])) blocked &= ~(1u << lane);
                    }
                }
                for (unsigned e = h.on_edge; e != 0; e &= e - 1) {
                    const int i = o + std::countr_zero(e);
                    TriangleHit th;
                    if (lane_hits(p, i, p.shear.ray(p.object, i), v, th) && blocks(i, k, th.b1, th.b2))
                        blocked |= 1u << (i - o);
                }
                if (blocked != 0) {
                    settle(g, blocked);
                    active &= ~blocked;
                }
            }
        });
    }
};

// The top level: each instance of a leaf gets the lanes that met the leaf, in its object space. Per group:
// to_object_space, safe_reciprocal and make_watertight_ray's shear, each as the scalar function computes it.
// With Occlusion, instances that cast no shadows are skipped (as Scene::any_hit skips them) and mesh leaves
// are OcclusionLeaf's; camera rays skip instances hidden from the camera (as Scene::closest_hit).
template <bool Occlusion>
struct TopLeaf {
    Packet& p;
    const Scene& scene;

    void to_object(const Instance& inst, int g, unsigned active, const float* entry) {
        using F = typename V::F;
        const int o = g * kWidth;
        const mat4& mt = inst.world_to_object;
        const Lanes& w = p.world;
        Lanes& r = p.object;
        const F wox = V::load(w.ox + o), woy = V::load(w.oy + o), woz = V::load(w.oz + o);
        const F wdx = V::load(w.dx + o), wdy = V::load(w.dy + o), wdz = V::load(w.dz + o);
        float* origin[3] = {r.ox + o, r.oy + o, r.oz + o};
        float* direction[3] = {r.dx + o, r.dy + o, r.dz + o};
        float* inverse[3] = {r.ix + o, r.iy + o, r.iz + o};
        F d[3];
        for (int i = 0; i < 3; ++i) {
            V::store(origin[i], V::add(V::add(V::mul(V::splat(mt[0][i]), wox), V::mul(V::splat(mt[1][i]), woy)),
                                       V::add(V::mul(V::splat(mt[2][i]), woz), V::splat(mt[3][i]))));
            d[i] = V::add(V::add(V::mul(V::splat(mt[0][i]), wdx), V::mul(V::splat(mt[1][i]), wdy)),
                          V::mul(V::splat(mt[2][i]), wdz));
            V::store(direction[i], d[i]);
            // safe_reciprocal: 1 / d where finite, else 1e30 with d's sign.
            const F rcp = V::div(V::splat(1.0f), d[i]);
            V::store(inverse[i], V::select(V::lt(V::abs(rcp), V::splat(kInfinity)), rcp,
                                           V::signed_like(V::splat(1e30f), d[i])));
        }
        V::store(r.t_min + o, V::load(w.t_min + o));
        V::store(r.t_max + o, V::load(w.t_max + o));
        V::store(p.top_entry + o, V::load(entry + o));
        // make_watertight_ray: kz is the axis of the largest |d| (ties as its comparisons break them).
        const unsigned gxy = V::bits(V::gt(V::abs(d[0]), V::abs(d[1])));
        const unsigned gxz = V::bits(V::gt(V::abs(d[0]), V::abs(d[2])));
        const unsigned gyz = V::bits(V::gt(V::abs(d[1]), V::abs(d[2])));
        const unsigned z_is_x = gxy & gxz, z_is_y = ~gxy & gyz;
        int kz = -1;
        if ((z_is_x & active) == active) kz = 0;
        else if ((z_is_y & active) == active) kz = 1;
        else if (((z_is_x | z_is_y) & active) == 0) kz = 2;
        const unsigned negative = kz >= 0 ? V::bits(V::lt(d[kz], V::splat(0.0f))) & active : 0;
        if (kz < 0 || (negative != 0 && negative != active)) {  // lanes disagree: one by one
            p.shear.group_axes[g] = -1;
            for (unsigned a = active; a != 0; a &= a - 1) {
                const int i = o + std::countr_zero(a);
                p.shear.set(i, make_watertight_ray(vec3(r.ox[i], r.oy[i], r.oz[i]), vec3(r.dx[i], r.dy[i], r.dz[i])));
            }
            return;
        }
        int kx = (kz + 1) % 3, ky = (kx + 1) % 3;
        if (negative != 0) std::swap(kx, ky);  // keeps the winding
        p.shear.group_axes[g] = kx | (ky << 2) | (kz << 4);
        V::store(p.shear.sx + o, V::div(d[kx], d[kz]));
        V::store(p.shear.sy + o, V::div(d[ky], d[kz]));
        V::store(p.shear.sz + o, V::div(V::splat(1.0f), d[kz]));
        for (int lane = 0; lane < kWidth; ++lane) p.shear.set_axes(o + lane, kx, ky, kz);
    }

    void operator()(std::uint32_t, const BvhNode& node, std::uint64_t lanes, const float* entry) {
        const Bvh& top = scene.top_level();
        for (std::uint32_t k = node.first; k < node.first + node.count; ++k) {
            const std::uint32_t instance = top.primitives[k];
            const Instance& inst = scene.instances()[instance];
            if constexpr (Occlusion) {
                if (!inst.options.casts_shadows) continue;
                lanes &= ~p.settled;
                if (lanes == 0) return;
            } else {
                if (!inst.options.seen_by(p.kind)) continue;  // as Scene::closest_hit skips it
            }
            for_each_group(lanes, [&](int g, unsigned active) { to_object(inst, g, active, entry); });
            const Mesh& mesh = *scene.meshes()[inst.mesh];
            const Scene* alpha_scene = scene.instance_has_alpha(instance) ? &scene : nullptr;
            std::conditional_t<Occlusion, OcclusionLeaf, MeshLeaf> leaf = [&] {
                if constexpr (Occlusion) return OcclusionLeaf{p, mesh, instance, alpha_scene};
                else return MeshLeaf{p, mesh, instance, alpha_scene};
            }();
            traverse_packet(mesh.bvh, p.object, lane_bounds(p.object, lanes), p, lanes, leaf);
        }
    }
};

// Traces rays (at most kMaxPacketRays): closest hits into p.hits, or with Occlusion whether each lane meets
// anything that casts shadows (p.settled). Lanes past the rays copy ray 0 and stay inactive.
template <bool Occlusion>
void trace(Packet& p, const Scene& scene, std::span<const Ray> rays) {
    using F = typename V::F;
    Lanes& w = p.world;
    for (int i = 0; i < kMaxPacketRays; ++i) {
        const Ray& ray = rays[static_cast<std::size_t>(i) < rays.size() ? static_cast<std::size_t>(i) : 0];
        w.ox[i] = ray.origin.x;
        w.oy[i] = ray.origin.y;
        w.oz[i] = ray.origin.z;
        w.dx[i] = ray.direction.x;
        w.dy[i] = ray.direction.y;
        w.dz[i] = ray.direction.z;
        w.t_min[i] = ray.t_min;
        w.t_max[i] = ray.t_max;
    }
    const float* direction[3] = {w.dx, w.dy, w.dz};
    float* inverse[3] = {w.ix, w.iy, w.iz};
    for (int o = 0; o < kMaxPacketRays; o += kWidth) {
        for (int a = 0; a < 3; ++a) {  // safe_reciprocal
            const F d = V::load(direction[a] + o);
            const F rcp = V::div(V::splat(1.0f), d);
            V::store(inverse[a] + o,
                     V::select(V::lt(V::abs(rcp), V::splat(kInfinity)), rcp, V::signed_like(V::splat(1e30f), d)));
        }
        V::store(p.bound + o, V::splat(kInfinity));
    }
    for (float& b : p.group_bound) b = kInfinity;
    const std::uint64_t lanes = rays.size() == 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << rays.size()) - 1;
    p.settled = 0;
    TopLeaf<Occlusion> leaf{p, scene};
    traverse_packet(scene.top_level(), p.world, lane_bounds(p.world, lanes), p, lanes, leaf);
}
