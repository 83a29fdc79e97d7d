#include "prune/shaft_polytope.hpp"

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
    Interval r{kInfinity, -kInfinity};
    for (int i = 0; i < vertex_count; ++i) {
        const double p = glm::dot(vertices[i], axis);
        r.lo = std::min(r.lo, p);
        r.hi = std::max(r.hi, p);
    }
    return r;
}

void ShaftPolytope::finish() {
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
}

bool separated(const ShaftPolytope& shaft, const std::array<dvec3, 3>& t, double gap) {
    for (int k = 0; k < shaft.axis_count; ++k)
        if (apart(shaft.extent[k], project_triangle(t, shaft.axes[k]), gap)) return true;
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

bool separated_box(const ShaftPolytope& shaft, const Bounds3& box, const dmat3& linear, const dvec3& offset,
                   double gap) {
    const dvec3 c = 0.5 * (dvec3(box.lo) + dvec3(box.hi));
    const dvec3 h = 0.5 * (dvec3(box.hi) - dvec3(box.lo));
    for (int k = 0; k < shaft.axis_count; ++k) {
        const dvec3& a = shaft.axes[k];
        const dvec3 b = glm::transpose(linear) * a;  // a·(L x + t) = (Lᵀa)·x + a·t
        const double mid = glm::dot(b, c) + glm::dot(a, offset);
        const double radius = glm::dot(glm::abs(b), h);
        // The radius is rounded up by a relative 1e-12 (far above double rounding, far below any gap).
        const Interval projected{mid - radius * (1.0 + 1e-12), mid + radius * (1.0 + 1e-12)};
        if (apart(shaft.extent[k], projected, gap)) return true;
    }
    return false;
}

void object_axes(const ShaftPolytope& shaft, const dmat3& linear, const dvec3& offset, ObjectAxes& out) {
    for (int k = 0; k < shaft.axis_count; ++k) {
        const dvec3& a = shaft.axes[k];
        out.b[k] = glm::transpose(linear) * a;
        out.shift[k] = glm::dot(a, offset);
    }
}

bool separated_box(const ShaftPolytope& shaft, const ObjectAxes& axes, const Bounds3& box, double gap) {
    const dvec3 c = 0.5 * (dvec3(box.lo) + dvec3(box.hi));
    const dvec3 h = 0.5 * (dvec3(box.hi) - dvec3(box.lo));
    for (int k = 0; k < shaft.axis_count; ++k) {
        const dvec3& b = axes.b[k];
        const double mid = glm::dot(b, c) + axes.shift[k];
        const double radius = glm::dot(glm::abs(b), h);
        const Interval projected{mid - radius * (1.0 + 1e-12), mid + radius * (1.0 + 1e-12)};
        if (apart(shaft.extent[k], projected, gap)) return true;
    }
    return false;
}

}  // namespace celbound
