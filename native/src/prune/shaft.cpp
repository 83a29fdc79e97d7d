// Longer than 400 lines: the soundness argument below and the code that follows it step by step
// (receiver, shaft, own plane, blocking test, verdict cache) stay together, each step beside its paragraph.
//
// Shaft proofs per triangle. The argument, in the order the code follows it:
//
// 1. The receiver. T = (w0, w1, w2) is the exact world triangle (object vertices through the instance's
//    float matrix, in double). The renderer shades points p within δ = surface_slack·m_lo of T and pushes
//    the shadow ray's origin by m(p) = 1e-4·max(1, |p|∞) ∈ [m_lo, m_hi] along its float geometric normal
//    n_f, on the light's side (offset_origin). n_f lies within η of the exact unit normal n (η bounds the
//    float cross product, the normal matrix and the normalisations), so when n·l clears 2η (sun) or the
//    light stands clearly in front of T's plane (local lights), the side picked is n's, and the origin lies
//    within δ_o = δ + η·m_hi + rounding of conv(T + n·[m_lo, m_hi]).
// 2. The shaft. From origin o = p + n·m the ray runs along l (sun), or parallel to pos − p for at most
//    (1 − 1e-4)·|pos − p| (local lights), i.e. through (1 − s)·p + s·pos + n·m: every ray point lies in
//    P = conv(T + n·[m_lo, m_hi] + l·[0, s_max]) (s_max past the scene's box) or conv(T ∪ {pos}) + n·[m_lo, m_hi],
//    up to δ_o. Both are polytopes with known vertices and edge directions (shaft_polytope.hpp).
// 3. The float test. The any-hit walk takes the ray to each instance's object space with world_to_object
//    (whose measured distance from the exact inverse is kept per instance) and tests triangles with the
//    watertight test; every rounding there moves the decision by at most τ, a few float epsilons times the
//    coordinates involved, in world and in object space (test_slack says which). A triangle separated
//    from P by more than δ_o + τ on some axis can therefore never be reported hit; BVH boxes separated
//    by more than the same bound for their coordinates hold only such triangles. Triangles on the
//    receiver's own plane, in its instance, are decided exactly instead (step 3b, own_plane below).
// 4. Shadowed: one occluder triangle O of a shadow-casting instance with every origin on its far side and
//    every ray (all lie in P) crossing its plane before t_max, at points inside O by more than the slack
//    each rounding can move a crossing: the watertight test then reports that hit (the robust slab test
//    lets the walk reach its leaf), so any_hit is true, while the coordinates stay within
//    kMaxShadowedMagnitude (beyond it the float test overflows and misses).
#include "prune/shaft.hpp"

#include "prune/shaft_polytope.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>

namespace celbound {

namespace {

// Turns the unit normal n to the sun's side (towards −direction) and returns their cosine, ≥ 0.
double face_the_sun(const Light& sun, dvec3& n) {
    const double c = glm::dot(n, -dvec3(sun.direction));
    if (c >= 0.0) return c;
    n = -n;
    return -c;
}

constexpr double kFloatEpsilon = 1.0 / 16777216.0;  // 2^-24: float's unit roundoff
constexpr double kOffsetScale = 1e-4;                // offset_origin: 1e-4·max(1, |p|∞)
constexpr double kRayStop = 1e-4;                    // shadow_ray: t_max = distance·(1 − 1e-4)
// Step 4 holds while the watertight test's products stay finite in float: its distance term is a sum of
// cubes of the coordinates (relative to the origin, sheared), which overflows past about 6e12, and then
// the test reports no hit. A shadow is proven only with every coordinate involved within this.
constexpr double kMaxShadowedMagnitude = 1e11;

double max_abs(const dvec3& v) { return std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)}); }

double max_abs(const Bounds3& b) { return std::max(max_abs(dvec3(b.lo)), max_abs(dvec3(b.hi))); }

// The ∞-norm (largest row sum) of a 3×3 matrix (glm: m[column][row]).
double infinity_norm(const dmat3& m) {
    double best = 0.0;
    for (int r = 0; r < 3; ++r) best = std::max(best, std::abs(m[0][r]) + std::abs(m[1][r]) + std::abs(m[2][r]));
    return best;
}

// What the float errors of rays met in one instance scale with.
struct InstanceFrame {
    dmat3 linear{1.0};      // object to world
    dvec3 offset{0.0};
    dmat3 abs_linear{1.0};  // |linear| and |offset|, componentwise (the magnitudes of its boxes in the world)
    dvec3 abs_offset{0.0};
    dmat3 inverse{1.0};     // world to object (exact, in double)
    dvec3 inverse_offset{0.0};
    double norm = 1.0;      // ‖linear‖∞
    double inverse_norm = 1.0;  // ‖inverse‖∞
    // ‖|linear|·|world_to_object|‖∞: what a rounding of each object-space component, relative to the
    // world components it is made of, amounts to back in world space (1 for rotations and scales alike).
    double mixing = 1.0;
    double inverse_error = 0.0;  // ‖object_to_world·world_to_object − I‖∞ (the float inverse's error)
    dmat3 normal_matrix{1.0};    // Instance::normal_to_world, as the renderer rounded it
    glm::dmat4 world_to_object{1.0};  // Instance::world_to_object, the float matrix to_object_space uses
    bool casts_shadows = true;
};

dmat3 abs_matrix(const dmat3& m) {
    dmat3 a;
    for (int c = 0; c < 3; ++c) a[c] = glm::abs(m[c]);
    return a;
}

InstanceFrame frame_of(const Instance& inst) {
    InstanceFrame f;
    const glm::dmat4 m(inst.object_to_world);
    const glm::dmat4 w(inst.world_to_object);
    f.linear = dmat3(m);
    f.offset = dvec3(m[3]);
    f.abs_linear = abs_matrix(f.linear);
    f.abs_offset = glm::abs(f.offset);
    f.inverse = glm::inverse(f.linear);
    f.inverse_offset = -(f.inverse * f.offset);
    f.norm = infinity_norm(f.linear);
    f.inverse_norm = infinity_norm(f.inverse);
    f.mixing = std::max(1.0, infinity_norm(f.abs_linear * abs_matrix(dmat3(w))));
    const glm::dmat4 e = m * w - glm::dmat4(1.0);
    for (int r = 0; r < 3; ++r)
        f.inverse_error = std::max(f.inverse_error, std::abs(e[0][r]) + std::abs(e[1][r]) + std::abs(e[2][r]) +
                                                        std::abs(e[3][r]));
    if (!std::isfinite(f.mixing + f.inverse_norm + f.inverse_error)) f.mixing = f.inverse_error = kInfinity;
    f.normal_matrix = dmat3(inst.normal_to_world);
    f.world_to_object = w;
    f.casts_shadows = inst.options.casts_shadows;
    return f;
}

// The magnitudes a ray test's roundings scale with: the origins' in world space and in the occluder's
// object space, and the occluder's (or its box's) in world and object space.
struct Magnitudes {
    double origin_world = 0.0;
    double origin_object = 0.0;
    double world = 0.0;
    double object = 0.0;
};

// τ: how far the float any-hit test of instance f can move a decision (world distance). 64ε covers a few
// roundings each of: the origin and the direction taken to object space (componentwise relative to what
// they are made of, so `mixing` takes them back to world space, also along the ray's reach), and the
// watertight test's differences, shear, edge functions and distance (relative to object-space
// magnitudes, taken back by ‖linear‖), plus the float inverse's own error over the reach.
double test_slack(const InstanceFrame& f, const Magnitudes& m) {
    const double reach = m.origin_world + m.world;  // |o| + t·|d| wherever the ray meets the geometry
    return 64.0 * kFloatEpsilon *
               (f.norm * (m.origin_object + m.object) + f.mixing * (m.origin_world + reach + max_abs(f.offset))) +
           4.0 * f.inverse_error * (reach + 1.0);
}

struct Receiver {
    std::array<dvec3, 3> w{};
    dvec3 normal{0.0};  // exact unit normal, turned to the light's side
    double m_lo = 0.0, m_hi = 0.0;
    double scale = 0.0;         // |p|∞ bound over the origins
    double origin_slack = 0.0;  // δ_o
    double delta = 0.0;         // δ: how far the shaded points lie from T
    double eta = 0.0;           // η: the float normal's distance from n
    double lower = 0.0;         // |p|∞ ≥ lower − δ over the shaded points
};

}  // namespace

struct ShaftTester::Context {
    std::vector<InstanceFrame> frames;
    Bounds3 scene_box;  // the top level's root box (float, as built)
    // Over the instances that cast shadows, what bounds τ of any of their triangles from above, given the
    // origins' world magnitude S and the scene box's B: 64ε(condition·S + fixed + mixing·(2S + B)) +
    // 4·inverse_error·(2S + B + 1) (the origins' object magnitude is at most ‖inverse‖·S + |inverse_offset|).
    double condition_max = 1.0;
    double fixed_max = 0.0;
    double mixing_max = 1.0;
    double inverse_error_max = 0.0;
    std::vector<std::uint32_t> stack;  // scratch of the BVH walks
    ObjectAxes axes, mesh_axes;        // the shaft's axes for the top level's boxes and one mesh's
};

ShaftStats& ShaftStats::operator+=(const ShaftStats& o) {
    shaft_tests += o.shaft_tests;
    proven_lit += o.proven_lit;
    proven_shadowed += o.proven_shadowed;
    boxes_tested += o.boxes_tested;
    candidates_tested += o.candidates_tested;
    coplanar_skipped += o.coplanar_skipped;
    seconds += o.seconds;
    return *this;
}

ShaftTester::ShaftTester(const Scene& scene, const ShaftOptions& options)
    : scene_(scene), options_(options), context_(std::make_unique<Context>()) {
    options_.surface_slack = std::clamp(options_.surface_slack, 1e-6, 0.5);
    Context& c = *context_;
    c.frames.reserve(scene.instances().size());
    for (std::size_t i = 0; i < scene.instances().size(); ++i) {
        const Instance& inst = scene.instances()[i];
        c.frames.push_back(frame_of(inst));
        const InstanceFrame& f = c.frames.back();
        const Mesh& mesh = *scene.meshes()[inst.mesh];
        if (mesh.bvh.nodes.empty() || !f.casts_shadows) continue;
        const double object_scale = max_abs(mesh.bvh.nodes[0].box);
        c.condition_max = std::max(c.condition_max, f.norm * f.inverse_norm);
        c.fixed_max = std::max(c.fixed_max,
                               f.norm * (max_abs(f.inverse_offset) + object_scale) + f.mixing * max_abs(f.offset));
        c.mixing_max = std::max(c.mixing_max, f.mixing);
        c.inverse_error_max = std::max(c.inverse_error_max, f.inverse_error);
    }
    if (!scene.top_level().nodes.empty()) c.scene_box = scene.top_level().nodes[0].box;
}

ShaftTester::~ShaftTester() = default;

namespace {

// Step 1 of the argument: the receiver, or false when its shadow rays' side or origins cannot be bounded.
// With `region`, T is that part of the triangle (its corners as barycentric (b1, b2), exact in double
// for a cell's dyadic corners up to the rounding of its growth, far below δ); the normal stays the
// triangle's, which is what the renderer computes at every point of it.
bool make_receiver(const InstanceFrame& f, const std::array<vec3, 3>& object, const Light& light, double slack,
                   const std::array<glm::dvec2, 3>* region, Receiver& r) {
    const vec3 float_cross = glm::cross(object[1] - object[0], object[2] - object[0]);
    if (!(glm::dot(float_cross, float_cross) > 0.0f) || !all_finite(float_cross)) return false;
    for (int i = 0; i < 3; ++i) r.w[i] = f.linear * dvec3(object[i]) + f.offset;
    const dvec3 c = glm::cross(r.w[1] - r.w[0], r.w[2] - r.w[0]);
    if (region) {
        const std::array<dvec3, 3> whole = r.w;
        for (int i = 0; i < 3; ++i)
            r.w[i] = whole[0] + (whole[1] - whole[0]) * (*region)[i].x + (whole[2] - whole[0]) * (*region)[i].y;
    }
    const double area2 = glm::length(c);
    if (!(area2 > 0.0) || !std::isfinite(area2)) return false;
    dvec3 n = c / area2;
    // η: the float normal's distance from n. Its object-space cross product errs by a few ε·|e1||e2| (the
    // relative error grows as the triangle's angle at w0 shrinks), the product with the normal matrix N by
    // a few ε·|N|·|u| against |N·u|, the two normalisations by a few ε.
    const dvec3 e1(object[1] - object[0]), e2(object[2] - object[0]);
    const dvec3 u_cross = glm::cross(e1, e2);
    const double sine = glm::length(u_cross) / (glm::length(e1) * glm::length(e2));
    const dvec3 u = u_cross / glm::length(u_cross);
    const double normal_spread = max_abs(abs_matrix(f.normal_matrix) * glm::abs(u)) / max_abs(f.normal_matrix * u);
    const double eta = 16.0 * kFloatEpsilon * (1.0 / sine + 2.0 * normal_spread + 1.0);
    if (!(eta < 1e-3)) return false;

    // |p|∞ over T: at least the distance of 0 from T's extent on the farthest axis, at most its largest vertex.
    double lower = 0.0, upper = 0.0;
    for (int a = 0; a < 3; ++a) {
        const double lo = std::min({r.w[0][a], r.w[1][a], r.w[2][a]});
        const double hi = std::max({r.w[0][a], r.w[1][a], r.w[2][a]});
        lower = std::max(lower, lo > 0.0 ? lo : (hi < 0.0 ? -hi : 0.0));
        upper = std::max({upper, std::abs(lo), std::abs(hi)});
    }
    const double delta = slack * kOffsetScale * std::max(1.0, lower);
    // The float margin 1e-4f·max(1, |p|∞) is within a relative 1e-5 of the real one.
    r.m_lo = kOffsetScale * std::max(1.0, lower - delta) * (1.0 - 1e-5);
    r.m_hi = kOffsetScale * std::max(1.0, upper + delta) * (1.0 + 1e-5);
    r.scale = upper + delta + r.m_hi;
    r.origin_slack = delta + eta * r.m_hi + 4.0 * kFloatEpsilon * r.scale;
    r.delta = delta;
    r.eta = eta;
    r.lower = lower;

    if (light.type == LightType::Sun) {
        const double cos_l = face_the_sun(light, n);
        // offset_origin's float dot(l, n_f) must come out positive: n_f is within η of n, the dot a few ε.
        if (!(cos_l > 2.0 * eta + 1e-6)) return false;
    } else {
        const dvec3 pos(light.position);
        double h[3], d_max = 0.0;
        for (int i = 0; i < 3; ++i) {
            h[i] = glm::dot(n, pos - r.w[i]);
            d_max = std::max(d_max, glm::length(pos - r.w[i]));
        }
        if (h[0] < 0.0) {
            n = -n;
            for (double& x : h) x = -x;
        }
        // Every point p within δ of T sees the light in front of its plane, at a cosine that clears η.
        const double h_min = std::min({h[0], h[1], h[2]}) - delta;
        if (!(h_min > 0.0) || !((h_min / (d_max + delta)) > 2.0 * eta + 1e-6)) return false;
    }
    r.normal = n;
    return true;
}

// Step 2: the polytope holding every ray point (up to δ_o). Vertices 0..5 are the lifted receiver.
void make_shaft(const Receiver& r, const Light& light, const Bounds3& scene_box, ShaftPolytope& p) {
    p = ShaftPolytope{};
    for (const double m : {r.m_lo, r.m_hi})
        for (const dvec3& v : r.w) p.add_vertex(v + r.normal * m);
    p.add_edge(r.w[1] - r.w[0]);
    p.add_edge(r.w[2] - r.w[1]);
    p.add_edge(r.w[0] - r.w[2]);
    p.add_edge(r.normal);
    if (light.type == LightType::Sun) {
        const dvec3 l = -dvec3(light.direction);
        // Far enough that every point of the scene's box (so every occluder) lies nearer than s_max.
        double reach = 1.0;
        if (!is_empty(scene_box)) {
            const dvec3 lo(scene_box.lo), hi(scene_box.hi);
            reach += glm::length(hi - lo) + glm::length(r.w[0] - 0.5 * (lo + hi));
        }
        const double s_max = 2.0 * (reach + glm::length(r.w[1] - r.w[0]) + glm::length(r.w[2] - r.w[0]));
        for (int i = 0; i < 6; ++i) p.add_vertex(p.vertices[i] + l * s_max);
        p.add_edge(l);
    } else {
        const dvec3 pos(light.position);
        p.add_vertex(pos + r.normal * r.m_lo);
        p.add_vertex(pos + r.normal * r.m_hi);
        for (const dvec3& v : r.w) p.add_edge(pos - v);
    }
    p.finish();
}

// Step 3b: the receiver's own plane, decided exactly rather than with the slack τ (which, for a receiver
// many times larger than max(1, |p|∞), exceeds the origins' offset, so that the receiver and its coplanar
// neighbours could never be told apart from the shaft). Let the receiver's float object-space vertices
// share coordinate k, = c, so its plane is x_k = c. Suppose every shadow ray's float object-space
// direction d has |d_k| > |d_j| (j ≠ k) strictly, so that make_watertight_ray picks kz = k whatever its
// tie rules, with one sign s = sign(d_k), and every float object-space origin has s·(o_k − c) ≥ 0. Then
// intersect_triangle reports no hit on any triangle whose three vertices have coordinate k equal to c:
// a_kz = b_kz = c_kz = fl(c − o_k) exactly alike, so az = bz = cz = ζ = fl(sz·fl(c − o_k)), where
// sign(sz) = s and a rounding never flips a sign, so s·ζ ≤ 0 and ζ has sign −s or is 0. The test goes
// on only with u, v, w all ≥ 0 or all ≤ 0 (sign σ, not all 0), so det = fl(u + v + w) has sign σ, and
// T = u·ζ + v·ζ + w·ζ is a sum of terms of sign σ·sign(ζ) (or 0), which every rounding, fused or not and
// in any order, keeps of that sign or 0: t = T·(1/det) is ≤ 0 or NaN (T = 0, det tiny), never > t_min = 0.
// The double-precision retry of u, v, w changes nothing of this. What remains is bounding d and o:
// - d = fl(W·l), W = world_to_object's linear part (float), each component within 3.01ε·|W_i|₁·|l|∞ of
//   W_i·l (γ3); l = to_light is −direction for a sun (exactly), else fl((pos − p)/|pos − p|), which is
//   pos − p scaled by a positive factor with each component within 2.01ε more: a positive scale changes
//   neither kz nor s, so it suffices that (s·W_k ∓ W_j)·y > 8ε·(|W_k|₁ + |W_j|₁)·|y|∞ for every
//   y = pos − p, p within δ of T. That is affine in p: checked at T's vertices with |s·W_k ∓ W_j|·δ less.
// - o_k = fl(W·x + W₃)_k for the float origin x = fl(p + n_f·m(p)). Its exact preimage value
//   (M⁻¹(x − offset))_k − c = row_k(M⁻¹)·(x − w0) = |row_k(M⁻¹)|·h(x), h the signed height above T's plane
//   along its unit normal ±row_k(M⁻¹)/|·| (checked to be n's side for s), and h(x) ≥ m(p)(1 − η) − δ −
//   ε(√3|x|∞ + m(p)), m(p) = 1e-4·P, P = max(1, |p|∞) ≥ max(1, lower − δ). The float o_k differs from it
//   by at most 4.01ε(|W_k|₁·|x|∞ + |W₃k|) (γ3 of the four-term sum) plus |row_k(M⁻¹)|₁·inverse_error·
//   max(1, |x|∞) (the float inverse's error). Every term scales with P but δ and the translation's, so
//   checking the inequality at P's lower bound suffices once its coefficient of P is positive.
struct OwnPlane {
    bool on = false;
    int k = 0;
    float c = 0.0f;
};

OwnPlane own_plane(const InstanceFrame& f, const std::array<vec3, 3>& object, const Receiver& r, const Light& light) {
    OwnPlane plane;
    const dmat3 w(f.world_to_object);  // w[column][row]
    auto row = [&](int i) { return dvec3(w[0][i], w[1][i], w[2][i]); };
    auto norm1 = [](const dvec3& v) { return std::abs(v.x) + std::abs(v.y) + std::abs(v.z); };
    std::array<dvec3, 3> gens;
    int count = 0;
    double spread = 0.0, reach = 0.0;  // the directions' slack (δ for local lights) and their |y|∞ bound
    if (light.type == LightType::Sun) {
        gens[count++] = -dvec3(light.direction);
        reach = max_abs(gens[0]);
    } else {
        const dvec3 pos(light.position);
        for (int i = 0; i < 3; ++i) {
            gens[count++] = pos - r.w[i];
            reach = std::max(reach, max_abs(gens[i]));
        }
        spread = r.delta;
        reach += r.delta;
    }
    const dvec3 d0 = w * gens[0];
    const int k = std::abs(d0.x) > std::abs(d0.y) ? (std::abs(d0.x) > std::abs(d0.z) ? 0 : 2)
                                                  : (std::abs(d0.y) > std::abs(d0.z) ? 1 : 2);
    if (!(d0[k] != 0.0) || !std::isfinite(d0[k])) return plane;
    const double s = d0[k] > 0.0 ? 1.0 : -1.0;
    if (!(object[0][k] == object[1][k] && object[1][k] == object[2][k])) return plane;
    for (int j = 0; j < 3; ++j) {
        if (j == k) continue;
        const double err = 8.0 * kFloatEpsilon * (norm1(row(k)) + norm1(row(j))) * reach;
        for (const double side : {1.0, -1.0}) {
            const dvec3 a = s * row(k) - side * row(j);
            for (int g = 0; g < count; ++g)
                if (!(glm::dot(a, gens[g]) - glm::length(a) * spread > err)) return plane;
        }
    }
    // The origins' side: the exact inverse's row k is the plane's normal (times |row_k(M⁻¹)|).
    const dvec3 inv_row(f.inverse[0][k], f.inverse[1][k], f.inverse[2][k]);
    const double k_fac = glm::length(inv_row);
    if (!(k_fac > 0.0) || !std::isfinite(k_fac)) return plane;
    const double side = glm::dot(inv_row, r.normal) / k_fac;  // ±1 up to rounding
    if (!(s * side > 0.999)) return plane;
    const double p_lo = std::max(1.0, r.lower - r.delta);
    const double x_over_p = 1.0 + 2.0 * kOffsetScale;  // |x|∞ ≤ P + m(p)(1 + 1e-5) + its rounding
    const double inverse_error = f.inverse_error + 1e-14 * f.mixing;  // and its own double rounding
    const double coefficient =
        k_fac * (kOffsetScale * (1.0 - 1e-5) * (1.0 - r.eta - 1e-9) - kFloatEpsilon * (1.7321 * x_over_p + kOffsetScale)) -
        x_over_p * (4.01 * kFloatEpsilon * norm1(row(k)) + norm1(inv_row) * inverse_error);
    const double fixed = k_fac * (r.delta + 1e-14 * r.scale) + 4.01 * kFloatEpsilon * std::abs(f.world_to_object[3][k]);
    if (!(coefficient > 0.0) || !(coefficient * p_lo > fixed) || !std::isfinite(coefficient + fixed)) return plane;
    plane.on = true;
    plane.k = k;
    plane.c = object[0][k];
    return plane;
}

// The low `bits` bits of x in reverse order.
std::size_t reverse_bits(std::size_t x, int bits) {
    std::size_t r = 0;
    for (int b = 0; b < bits; ++b, x >>= 1) r = (r << 1) | (x & 1);
    return r;
}

enum class Blocking { NotBetween, Partly, Wholly };

// Step 4: whether occluder triangle `o` takes every ray of the shaft, with `gap` = δ_o + τ to spare
// (Wholly), or lies between the receiver and the light without covering it (Partly), or neither.
Blocking blocks_every_ray(const ShaftPolytope& p, const Light& light, const std::array<dvec3, 3>& o, double gap) {
    const dvec3 c = glm::cross(o[1] - o[0], o[2] - o[0]);
    const double len = glm::length(c);
    if (!(len > 0.0) || !std::isfinite(len)) return Blocking::NotBetween;
    dvec3 n = c / len;
    dvec3 inward[3];  // in O's plane, perpendicular to each edge, pointing into O (n is its CCW normal)
    for (int k = 0; k < 3; ++k) {
        const dvec3 e = glm::cross(n, o[(k + 1) % 3] - o[k]);
        const double el = glm::length(e);
        if (!(el > 0.0)) return Blocking::NotBetween;
        inward[k] = e / el;
    }
    // The crossing point y of a ray with O's plane, at cosine `cos_ray` to it, must lie inside O by the
    // slack the origin and the rounding can move it, plus the test's own.
    auto inside = [&](const dvec3& y, double cos_ray) {
        for (int k = 0; k < 3; ++k)
            if (!(glm::dot(inward[k], y - o[k]) > gap / cos_ray + gap)) return false;
        return true;
    };
    if (light.type == LightType::Sun) {
        const dvec3 l = -dvec3(light.direction);
        const double cos_l = face_the_sun(light, n);
        if (!(cos_l > 1e-3)) return Blocking::NotBetween;
        double h[6];
        for (int j = 0; j < 6; ++j) {
            h[j] = glm::dot(n, p.vertices[j] - o[0]);
            if (!(h[j] < -gap)) return Blocking::NotBetween;  // every origin below O's plane (the light above)
        }
        for (int j = 0; j < 6; ++j)
            if (!inside(p.vertices[j] + l * (-h[j] / cos_l), cos_l)) return Blocking::Partly;
        return Blocking::Wholly;
    }
    const dvec3 apex[2] = {p.vertices[6], p.vertices[7]};
    if (glm::dot(n, apex[0] - o[0]) < 0.0) n = -n;
    constexpr double stop = 1.0 - kRayStop - 1e-6;  // rays reach at least this fraction towards the apex
    for (int j = 0; j < 6; ++j) {
        const dvec3& x = p.vertices[j];
        if (!(glm::dot(n, x - o[0]) < -gap)) return Blocking::NotBetween;
        for (const dvec3& a : apex)  // crossed before the ray stops
            if (!(glm::dot(n, x + (a - x) * stop - o[0]) > gap)) return Blocking::NotBetween;
    }
    for (int j = 0; j < 6; ++j) {
        const dvec3& x = p.vertices[j];
        const double hx = glm::dot(n, x - o[0]);
        for (const dvec3& a : apex) {
            const dvec3 d = a - x;
            const double dn = glm::dot(n, d);
            const double cos_ray = dn / glm::length(d);
            if (!(cos_ray > 1e-3) || !inside(x + d * (-hx / dn), cos_ray)) return Blocking::Partly;
        }
    }
    return Blocking::Wholly;
}

}  // namespace

ShaftVerdict ShaftTester::classify(std::uint32_t instance, std::uint32_t triangle, const Light& light,
                                   const std::array<glm::dvec2, 3>* region) {
    if (!light.cast_shadows) return ShaftVerdict::Lit;  // no shadow ray is ever cast towards it
    const auto start = std::chrono::steady_clock::now();
    ++stats_.shaft_tests;
    Context& c = *context_;
    ShaftVerdict verdict = ShaftVerdict::Undecided;
    auto finish = [&] {
        stats_.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        if (verdict == ShaftVerdict::Lit) ++stats_.proven_lit;
        if (verdict == ShaftVerdict::Shadowed) ++stats_.proven_shadowed;
        return verdict;
    };
    if (instance >= scene_.instances().size()) return finish();
    const Instance& inst = scene_.instances()[instance];
    const MeshData& data = scene_.meshes()[inst.mesh]->data;
    if (triangle >= data.triangles.size()) return finish();
    const uvec3 t = data.triangles[triangle];
    Receiver r;
    if (!make_receiver(c.frames[instance], {data.positions[t.x], data.positions[t.y], data.positions[t.z]}, light,
                       options_.surface_slack, region, r))
        return finish();
    ShaftPolytope shaft;
    make_shaft(r, light, c.scene_box, shaft);
    const OwnPlane own =
        own_plane(c.frames[instance], {data.positions[t.x], data.positions[t.y], data.positions[t.z]}, r, light);

    // Occluders that lie between the receiver and the light are tried as the one that blocks all, up to
    // shadow_candidates of them, among at most four times as many that the shaft meets.
    int blocker_tries = options_.prove_shadowed ? std::max(0, options_.shadow_candidates) : 0;
    int meetings_left = 4 * blocker_tries;
    // Walks the top level, then each met instance's mesh BVH; returns false at the first triangle that may
    // lie on a shadow ray (after trying it as the blocker of all), true when every triangle is clear.
    const Bvh& top = scene_.top_level();
    const double scene_scale = max_abs(c.scene_box);
    const double top_gap =
        r.origin_slack +
        2.0 * (64.0 * kFloatEpsilon *
                   (c.condition_max * r.scale + c.fixed_max + c.mixing_max * (2.0 * r.scale + scene_scale)) +
               4.0 * c.inverse_error_max * (2.0 * r.scale + scene_scale + 1.0));
    std::vector<std::uint32_t>& stack = c.stack;
    stack.clear();
    if (!top.nodes.empty()) stack.push_back(0);
    bool clear = true;
    ObjectAxes& axes = c.axes;
    object_axes(shaft, dmat3(1.0), dvec3(0.0), axes);
    while (!stack.empty() && verdict == ShaftVerdict::Undecided) {
        const BvhNode& node = top.nodes[stack.back()];
        stack.pop_back();
        ++stats_.boxes_tested;
        if (separated_box(axes, node.box, top_gap)) continue;
        if (!node.is_leaf()) {
            stack.push_back(node.first);
            stack.push_back(node.first + 1);
            continue;
        }
        for (std::uint32_t k = node.first; k < node.first + node.count && verdict == ShaftVerdict::Undecided; ++k) {
            const std::uint32_t occluder_instance = top.primitives[k];
            const InstanceFrame& f = c.frames[occluder_instance];
            if (!f.casts_shadows) continue;  // Scene::any_hit skips it
            const Mesh& mesh = *scene_.meshes()[scene_.instances()[occluder_instance].mesh];
            const bool own_instance = own.on && occluder_instance == instance;
            const bool alpha_instance = scene_.instance_has_alpha(occluder_instance);
            // The origins' magnitude in this instance's object space.
            double origin_object = 0.0;
            for (int i = 0; i < 6; ++i)
                origin_object = std::max(origin_object, max_abs(f.inverse * shaft.vertices[i] + f.inverse_offset));
            origin_object += f.inverse_norm * r.origin_slack;
            ObjectAxes& mesh_axes = c.mesh_axes;
            object_axes(shaft, f.linear, f.offset, mesh_axes);
            const std::size_t base = stack.size();
            stack.push_back(0);
            while (stack.size() > base && verdict == ShaftVerdict::Undecided) {
                const BvhNode& mnode = mesh.bvh.nodes[stack.back()];
                stack.pop_back();
                ++stats_.boxes_tested;
                // A box flat at x_k = c holds only triangles on the receiver's plane (step 3b).
                if (own_instance && mnode.box.lo[own.k] == own.c && mnode.box.hi[own.k] == own.c) {
                    stats_.coplanar_skipped += mnode.count;  // of a leaf; an inner box counts 0
                    continue;
                }
                const dvec3 corner = glm::max(glm::abs(dvec3(mnode.box.lo)), glm::abs(dvec3(mnode.box.hi)));
                const Magnitudes box{r.scale, origin_object,
                                     max_abs(f.abs_linear * corner + f.abs_offset), max_abs(corner)};
                const double box_gap = r.origin_slack + test_slack(f, box);
                if (separated_box(mesh_axes, mnode.box, box_gap)) continue;
                if (!mnode.is_leaf()) {
                    stack.push_back(mnode.first);
                    stack.push_back(mnode.first + 1);
                    continue;
                }
                for (std::uint32_t q = mnode.first; q < mnode.first + mnode.count; ++q) {
                    ++stats_.candidates_tested;
                    const auto& v = mesh.leaf_vertices[q];
                    if (own_instance && v[0][own.k] == own.c && v[1][own.k] == own.c && v[2][own.k] == own.c) {
                        ++stats_.coplanar_skipped;  // never reported hit (step 3b)
                        continue;
                    }
                    std::array<dvec3, 3> w;
                    double object_scale = 0.0, world_scale = 0.0;
                    for (int i = 0; i < 3; ++i) {
                        w[i] = f.linear * dvec3(v[i]) + f.offset;
                        object_scale = std::max(object_scale, max_abs(dvec3(v[i])));
                        world_scale = std::max(world_scale, max_abs(w[i]));
                    }
                    const double gap =
                        r.origin_slack + test_slack(f, Magnitudes{r.scale, origin_object, world_scale, object_scale});
                    if (separated(shaft, w, gap)) continue;
                    clear = false;
                    if (blocker_tries > 0) {
                        --meetings_left;
                        // Only an opaque occluder proves a shadow: a transparent one may let light through
                        // (its meeting the shaft still rules out "lit").
                        const bool opaque =
                            !alpha_instance || !scene_.material(scene_.material_index_of(scene_.instances()[occluder_instance],
                                                                                         mesh.bvh.primitives[q]))
                                                    .lets_rays_through();
                        const bool in_range = std::max({r.scale, origin_object, world_scale, object_scale}) <=
                                              kMaxShadowedMagnitude;
                        const Blocking b =
                            opaque && in_range ? blocks_every_ray(shaft, light, w, gap) : Blocking::NotBetween;
                        if (b == Blocking::Wholly) {
                            verdict = ShaftVerdict::Shadowed;
                            break;
                        }
                        if (b == Blocking::Partly) --blocker_tries;
                    }
                    if (blocker_tries == 0 || meetings_left <= 0) return finish();  // neither proof can succeed now
                }
            }
            stack.resize(std::min(stack.size(), base));
        }
    }
    if (verdict == ShaftVerdict::Undecided && clear) verdict = ShaftVerdict::Lit;
    return finish();
}

ShaftVerdict ShaftTester::classify_all(std::uint32_t instance, std::span<const std::uint32_t> triangles,
                                       const Light& light) {
    ShaftVerdict all = ShaftVerdict::Lit;
    for (std::size_t i = 0; i < triangles.size(); ++i) {
        const ShaftVerdict v = classify(instance, triangles[i], light);
        if (v == ShaftVerdict::Undecided) return v;
        if (i == 0) all = v;
        else if (v != all) return ShaftVerdict::Undecided;
    }
    return all;
}

bool triangle_proven_lit(const Scene& scene, std::uint32_t instance, std::uint32_t triangle, const Light& light) {
    ShaftTester tester(scene);
    return tester.triangle_proven_lit(instance, triangle, light);
}

void ShaftVerdictCache::sync(const Scene& scene, const std::vector<std::size_t>& receivers_per_mesh) {
    if (scene_ == &scene && version_ == scene.content_version() && table_ && receivers_ == receivers_per_mesh) return;
    scene_ = &scene;
    receivers_ = receivers_per_mesh;
    version_ = scene.content_version();
    instance_count_ = scene.instances().size();
    const std::size_t n = scene.lights().size() * instance_count_;
    table_ = std::make_unique<std::atomic<Slot*>[]>(n);
    for (std::size_t i = 0; i < n; ++i) table_[i].store(nullptr, std::memory_order_relaxed);
    storage_.clear();
}

ShaftVerdictCache::Slot* ShaftVerdictCache::slots(std::uint32_t light, std::uint32_t instance) {
    std::atomic<Slot*>& entry = table_[static_cast<std::size_t>(light) * instance_count_ + instance];
    Slot* s = entry.load(std::memory_order_acquire);
    if (s) return s;
    std::lock_guard lock(allocate_mutex_);
    s = entry.load(std::memory_order_acquire);
    if (s) return s;
    const std::size_t n = receivers_[scene_->instances()[instance].mesh];
    storage_.push_back(std::make_unique<Slot[]>(n));  // value-initialised: every verdict Unknown
    s = storage_.back().get();
    entry.store(s, std::memory_order_release);
    return s;
}

ShaftVerdict ShaftVerdictCache::verdict(ShaftTester& tester, std::uint32_t light, std::uint32_t instance,
                                        std::uint32_t receiver, const PruneHierarchy& hierarchy) {
    if (!scene_ || !table_ || light >= scene_->lights().size() || instance >= instance_count_) return ShaftVerdict::Undecided;
    if (receiver >= receivers_[scene_->instances()[instance].mesh] || receiver >= hierarchy.receiver_count())
        return ShaftVerdict::Undecided;
    Slot& slot = slots(light, instance)[receiver];
    const std::uint32_t stored = slot.load(std::memory_order_relaxed);
    const auto known = static_cast<ShaftVerdict>(stored & 3u);
    const std::uint32_t stamp = epoch_ << 2;
    if (known != ShaftVerdict::Unknown) {
        if ((stored & ~3u) != stamp) slot.store(stamp | (stored & 3u), std::memory_order_relaxed);
        return known;
    }
    // Two threads may both compute it; they agree, so either store is right.
    const std::size_t triangles = hierarchy.leaf_of_triangle.size();
    ShaftVerdict v;
    if (receiver < triangles) {
        v = tester.classify(instance, receiver, scene_->lights()[light]);
    } else {
        const PruneCell& cell = hierarchy.cells[receiver - triangles];
        const std::array<glm::dvec2, 3> region = grown_corners(cell);
        v = tester.classify(instance, cell.triangle, scene_->lights()[light], &region);
    }
    slot.store(stamp | static_cast<std::uint32_t>(v), std::memory_order_relaxed);
    return v;
}

ShaftVerdict ShaftVerdictCache::known(std::uint32_t light, std::uint32_t instance, std::uint32_t receiver) const {
    if (!scene_ || !table_ || light >= scene_->lights().size() || instance >= instance_count_) return ShaftVerdict::Unknown;
    const Slot* s = table_[static_cast<std::size_t>(light) * instance_count_ + instance].load(std::memory_order_acquire);
    if (!s || receiver >= receivers_[scene_->instances()[instance].mesh]) return ShaftVerdict::Unknown;
    const std::uint32_t stored = s[receiver].load(std::memory_order_relaxed);
    return (stored & ~3u) == (epoch_ << 2) ? static_cast<ShaftVerdict>(stored & 3u) : ShaftVerdict::Unknown;
}

ShaftVerdict ShaftVerdictCache::node_verdict(ShaftTester& tester, std::uint32_t light, std::uint32_t instance,
                                             std::span<const std::uint32_t> receivers, const PruneHierarchy& hierarchy) {
    // The receivers in bit-reversed order (a van der Corput sequence over their indices): they lie in
    // spatial order, so this spreads the first tests over the whole node and a node that is partly lit
    // meets a receiver that is not after about 1/f tests (f the share of such receivers), not after all
    // the lit ones that come first.
    ShaftVerdict all = ShaftVerdict::Unknown;
    const std::size_t n = receivers.size();
    const int bits = n > 1 ? static_cast<int>(std::bit_width(n - 1)) : 0;
    const std::size_t span = std::size_t{1} << bits;
    for (std::size_t j = 0; j < span; ++j) {
        const std::size_t i = bits ? reverse_bits(j, bits) : j;
        if (i >= n) continue;
        const ShaftVerdict v = verdict(tester, light, instance, receivers[i], hierarchy);
        if (v == ShaftVerdict::Undecided) return v;
        if (all == ShaftVerdict::Unknown) all = v;
        else if (v != all) return ShaftVerdict::Undecided;
    }
    return all == ShaftVerdict::Unknown ? ShaftVerdict::Lit : all;
}

}  // namespace celbound
