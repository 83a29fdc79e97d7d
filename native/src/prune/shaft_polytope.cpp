#include "prune/shaft_polytope.hpp"

#include "base/simd_lanes.hpp"

#include <algorithm>
#include <cmath>

namespace celbound {

namespace {

// Cross products of nearly parallel directions (sine below this) give no useful axis: skipping an axis
// only ever makes a test say "not separated".
constexpr double kMinSine = 1e-9;

bool unit_axis(const dvec3& a, const dvec3& b, dvec3& axis) {
    const dvec3 c = glm::cross(a, b);
    const double len = glm::length(c);
    if (!(len > kMinSine) || !std::isfinite(len)) return false;  // a and b are unit: len is the sine
    axis = c / len;
    return true;
}

Interval project_triangle(const std::array<dvec3, 3>& t, const dvec3& axis) {
    const double p0 = glm::dot(t[0], axis), p1 = glm::dot(t[1], axis), p2 = glm::dot(t[2], axis);
    return {std::min({p0, p1, p2}), std::max({p0, p1, p2})};
}

// Written so that a NaN anywhere gives false ("not separated").
bool apart(const Interval& a, const Interval& b, double gap) { return b.lo - a.hi > gap || a.lo - b.hi > gap; }

}  // namespace

void ShaftPolytope::add_edge(const dvec3& d) {
    const double len = glm::length(d);
    if (!(len > 0.0) || !std::isfinite(len)) return;
    edges[edge_count++] = d / len;
}

Interval ShaftPolytope::project(const dvec3& axis) const {
#if defined(CELBOUND_LANES_SSE2)
    const __m128d ax = _mm_set1_pd(axis.x), ay = _mm_set1_pd(axis.y), az = _mm_set1_pd(axis.z);
    __m128d lo = _mm_set1_pd(kInfinity), hi = _mm_set1_pd(-kInfinity);
    for (int i = 0; i < paired_count; i += 2) {
        const __m128d p = _mm_add_pd(_mm_add_pd(_mm_mul_pd(_mm_load_pd(&vx[i]), ax), _mm_mul_pd(_mm_load_pd(&vy[i]), ay)),
                                     _mm_mul_pd(_mm_load_pd(&vz[i]), az));
        lo = _mm_min_pd(p, lo);  // p < lo ? p : lo, as std::min(lo, p)
        hi = _mm_max_pd(p, hi);  // p > hi ? p : hi, as std::max(hi, p)
    }
    alignas(16) double l[2], h[2];
    _mm_store_pd(l, lo);
    _mm_store_pd(h, hi);
    return {std::min(l[0], l[1]), std::max(h[0], h[1])};
#else
    Interval r{kInfinity, -kInfinity};
    for (int i = 0; i < vertex_count; ++i) {
        const double p = glm::dot(vertices[i], axis);
        r.lo = std::min(r.lo, p);
        r.hi = std::max(r.hi, p);
    }
    return r;
#endif
}

void ShaftPolytope::finish() {
    paired_count = round_up_to_pair(vertex_count);
    for (int i = 0; i < paired_count; ++i) {
        const dvec3& v = vertices[std::min(i, vertex_count - 1)];
        vx[i] = v.x;
        vy[i] = v.y;
        vz[i] = v.z;
    }
    axis_count = 0;
    for (int c = 0; c < 3; ++c) {
        dvec3 a(0.0);
        a[c] = 1.0;
        axes[axis_count++] = a;
    }
    for (int i = 0; i < edge_count; ++i)
        for (int j = i + 1; j < edge_count; ++j) {
            if (!unit_axis(edges[i], edges[j], axes[axis_count])) continue;
            // The same axis twice (the receiver's three edges give its normal three times) separates
            // nothing the first did not: skipping one only ever makes a test say "not separated".
            bool repeated = false;
            for (int k = 3; k < axis_count && !repeated; ++k)
                repeated = std::abs(glm::dot(axes[k], axes[axis_count])) > 1.0 - 1e-12;
            if (!repeated) ++axis_count;
        }
    for (int k = 0; k < axis_count; ++k) extent[k] = project(axes[k]);
    paired_axes = round_up_to_pair(axis_count);
    for (int k = 0; k < paired_axes; ++k) {
        const bool pad = k == axis_count;
        axis_x[k] = pad ? 0.0 : axes[k].x;
        axis_y[k] = pad ? 0.0 : axes[k].y;
        axis_z[k] = pad ? 0.0 : axes[k].z;
        extent_lo[k] = pad ? -kInfinity : extent[k].lo;
        extent_hi[k] = pad ? kInfinity : extent[k].hi;
    }
}

namespace {

// Whether one of the polytope's face axes separates the triangle by more than gap: each vertex's dot
// product summed x, y, z in that order, as project_triangle's glm::dot.
bool separated_on_face_axes(const ShaftPolytope& shaft, const std::array<dvec3, 3>& t, double gap) {
#if defined(CELBOUND_LANES_SSE2)
    const __m128d vgap = _mm_set1_pd(gap);
    for (int k = 0; k < shaft.paired_axes; k += 2) {
        const __m128d x = _mm_load_pd(&shaft.axis_x[k]), y = _mm_load_pd(&shaft.axis_y[k]),
                      z = _mm_load_pd(&shaft.axis_z[k]);
        __m128d p[3];
        for (int i = 0; i < 3; ++i)
            p[i] = _mm_add_pd(_mm_add_pd(_mm_mul_pd(_mm_set1_pd(t[i].x), x), _mm_mul_pd(_mm_set1_pd(t[i].y), y)),
                              _mm_mul_pd(_mm_set1_pd(t[i].z), z));
        // The triangle's extent; min and max of finite values are exact in any order. A NaN (which double
        // coordinates of float scenes never make) leaves its axis unable to separate.
        const __m128d lo = _mm_min_pd(_mm_min_pd(p[0], p[1]), p[2]);
        const __m128d hi = _mm_max_pd(_mm_max_pd(p[0], p[1]), p[2]);
        const __m128d ordered = _mm_and_pd(_mm_and_pd(_mm_cmpord_pd(p[0], p[0]), _mm_cmpord_pd(p[1], p[1])),
                                           _mm_cmpord_pd(p[2], p[2]));
        const __m128d above = _mm_cmpgt_pd(_mm_sub_pd(lo, _mm_load_pd(&shaft.extent_hi[k])), vgap);
        const __m128d below = _mm_cmpgt_pd(_mm_sub_pd(_mm_load_pd(&shaft.extent_lo[k]), hi), vgap);
        if (_mm_movemask_pd(_mm_and_pd(_mm_or_pd(above, below), ordered)) != 0) return true;
    }
    return false;
#else
    for (int k = 0; k < shaft.axis_count; ++k)
        if (apart(shaft.extent[k], project_triangle(t, shaft.axes[k]), gap)) return true;
    return false;
#endif
}

}  // namespace

bool separated(const ShaftPolytope& shaft, const std::array<dvec3, 3>& t, double gap) {
    if (separated_on_face_axes(shaft, t, gap)) return true;
    const dvec3 e[3] = {t[1] - t[0], t[2] - t[1], t[0] - t[2]};
    dvec3 unit_e[3];
    bool edge_ok[3];
    for (int i = 0; i < 3; ++i) {
        const double len = glm::length(e[i]);
        edge_ok[i] = len > 0.0 && std::isfinite(len);
        unit_e[i] = edge_ok[i] ? e[i] / len : dvec3(0.0);
    }
    dvec3 axis;
    if (edge_ok[0] && edge_ok[1] && unit_axis(unit_e[0], unit_e[1], axis) &&
        apart(shaft.project(axis), project_triangle(t, axis), gap))
        return true;
    for (int i = 0; i < shaft.edge_count; ++i)
        for (int j = 0; j < 3; ++j)
            if (edge_ok[j] && unit_axis(shaft.edges[i], unit_e[j], axis) &&
                apart(shaft.project(axis), project_triangle(t, axis), gap))
                return true;
    return false;
}

void object_axes(const ShaftPolytope& shaft, const dmat3& linear, const dvec3& offset, ObjectAxes& out) {
    // The polytope's padded axes: the pad's zero axis maps to a zero axis (and shift), its extent stays
    // everything, so it never separates here either.
    out.count = shaft.paired_axes;
    for (int k = 0; k < out.count; ++k) {
        const dvec3 a(shaft.axis_x[k], shaft.axis_y[k], shaft.axis_z[k]);
        const dvec3 b = glm::transpose(linear) * a;  // a·(L x + t) = (Lᵀa)·x + a·t
        out.bx[k] = b.x;
        out.by[k] = b.y;
        out.bz[k] = b.z;
        out.ax[k] = std::abs(b.x);
        out.ay[k] = std::abs(b.y);
        out.az[k] = std::abs(b.z);
        out.shift[k] = glm::dot(a, offset);
        out.lo[k] = shaft.extent_lo[k];
        out.hi[k] = shaft.extent_hi[k];
    }
}

// The radius is rounded up by a relative 1e-12 (far above double rounding, far below any gap).
constexpr double kRadiusGrowth = 1.0 + 1e-12;

bool separated_box(const ObjectAxes& axes, const Bounds3& box, double gap) {
    const double cx = 0.5 * (double(box.lo.x) + double(box.hi.x)), hx = 0.5 * (double(box.hi.x) - double(box.lo.x));
    const double cy = 0.5 * (double(box.lo.y) + double(box.hi.y)), hy = 0.5 * (double(box.hi.y) - double(box.lo.y));
    const double cz = 0.5 * (double(box.lo.z) + double(box.hi.z)), hz = 0.5 * (double(box.hi.z) - double(box.lo.z));
#if defined(CELBOUND_LANES_SSE2)
    const __m128d vcx = _mm_set1_pd(cx), vcy = _mm_set1_pd(cy), vcz = _mm_set1_pd(cz);
    const __m128d vhx = _mm_set1_pd(hx), vhy = _mm_set1_pd(hy), vhz = _mm_set1_pd(hz);
    const __m128d vgap = _mm_set1_pd(gap), growth = _mm_set1_pd(kRadiusGrowth);
    for (int k = 0; k < axes.count; k += 2) {
        const __m128d mid = _mm_add_pd(
            _mm_add_pd(_mm_add_pd(_mm_mul_pd(_mm_load_pd(&axes.bx[k]), vcx), _mm_mul_pd(_mm_load_pd(&axes.by[k]), vcy)),
                       _mm_mul_pd(_mm_load_pd(&axes.bz[k]), vcz)),
            _mm_load_pd(&axes.shift[k]));
        const __m128d radius = _mm_mul_pd(
            _mm_add_pd(_mm_add_pd(_mm_mul_pd(_mm_load_pd(&axes.ax[k]), vhx), _mm_mul_pd(_mm_load_pd(&axes.ay[k]), vhy)),
                       _mm_mul_pd(_mm_load_pd(&axes.az[k]), vhz)),
            growth);
        // apart(): the box's low end beyond the polytope's high end, or the polytope's low end beyond the
        // box's high end, by more than gap (false for a NaN, as the ordered compares are).
        const __m128d above = _mm_cmpgt_pd(_mm_sub_pd(_mm_sub_pd(mid, radius), _mm_load_pd(&axes.hi[k])), vgap);
        const __m128d below = _mm_cmpgt_pd(_mm_sub_pd(_mm_load_pd(&axes.lo[k]), _mm_add_pd(mid, radius)), vgap);
        if (_mm_movemask_pd(_mm_or_pd(above, below)) != 0) return true;
    }
    return false;
#else
    for (int k = 0; k < axes.count; ++k) {
        const double mid = axes.bx[k] * cx + axes.by[k] * cy + axes.bz[k] * cz + axes.shift[k];
        const double radius = (axes.ax[k] * hx + axes.ay[k] * hy + axes.az[k] * hz) * kRadiusGrowth;
        if (apart(Interval{axes.lo[k], axes.hi[k]}, Interval{mid - radius, mid + radius}, gap)) return true;
    }
    return false;
#endif
}

}  // namespace celbound
