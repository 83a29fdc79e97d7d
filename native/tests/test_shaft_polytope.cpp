// The shaft polytope's separating-axis tests (shaft_polytope.hpp) take two axes or two vertices at a time:
// they must decide exactly as the one-at-a-time formulas their header states, on every input, so that a
// proof's verdict does not depend on the lanes that computed it.
#include "prune/shaft_polytope.hpp"

#include "test_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

namespace celbound {
namespace {

dvec3 random_dvec(std::mt19937& rng, double scale) {
    std::uniform_real_distribution<double> u(-scale, scale);
    return {u(rng), u(rng), u(rng)};
}

// A polytope of random vertices and edge directions, of every count up to the limits (odd and even, so
// that the padding of both lanes is met).
ShaftPolytope random_polytope(std::mt19937& rng) {
    ShaftPolytope p;
    const int vertices = std::uniform_int_distribution<int>(1, ShaftPolytope::kMaxVertices)(rng);
    const int edges = std::uniform_int_distribution<int>(0, ShaftPolytope::kMaxEdges)(rng);
    const dvec3 centre = random_dvec(rng, 50.0);
    for (int i = 0; i < vertices; ++i) p.add_vertex(centre + random_dvec(rng, 3.0));
    for (int i = 0; i < edges; ++i) p.add_edge(random_dvec(rng, 1.0));
    p.finish();
    return p;
}

Interval scalar_project(const ShaftPolytope& p, const dvec3& axis) {
    Interval r{kInfinity, -kInfinity};
    for (int i = 0; i < p.vertex_count; ++i) {
        const double d = glm::dot(p.vertices[i], axis);
        r.lo = std::min(r.lo, d);
        r.hi = std::max(r.hi, d);
    }
    return r;
}

bool scalar_apart(const Interval& a, const Interval& b, double gap) { return b.lo - a.hi > gap || a.lo - b.hi > gap; }

// separated_box's formula, one axis at a time.
bool scalar_separated_box(const ShaftPolytope& p, const Bounds3& box, const dmat3& linear, const dvec3& offset,
                          double gap) {
    const dvec3 c = 0.5 * (dvec3(box.lo) + dvec3(box.hi));
    const dvec3 h = 0.5 * (dvec3(box.hi) - dvec3(box.lo));
    for (int k = 0; k < p.axis_count; ++k) {
        const dvec3 b = glm::transpose(linear) * p.axes[k];
        const double mid = glm::dot(b, c) + glm::dot(p.axes[k], offset);
        const double radius = glm::dot(glm::abs(b), h) * (1.0 + 1e-12);
        if (scalar_apart(p.extent[k], Interval{mid - radius, mid + radius}, gap)) return true;
    }
    return false;
}

TEST(ShaftPolytopeLanes, ProjectionsAreTheDotProductsExtremes) {
    std::mt19937 rng(11);
    for (int trial = 0; trial < 2000; ++trial) {
        const ShaftPolytope p = random_polytope(rng);
        for (int a = 0; a < 4; ++a) {
            const dvec3 axis = glm::normalize(random_dvec(rng, 1.0));
            const Interval lanes = p.project(axis), scalar = scalar_project(p, axis);
            ASSERT_EQ(lanes.lo, scalar.lo);
            ASSERT_EQ(lanes.hi, scalar.hi);
        }
        for (int k = 0; k < p.axis_count; ++k) {
            ASSERT_EQ(p.extent[k].lo, scalar_project(p, p.axes[k]).lo);
            ASSERT_EQ(p.extent[k].hi, scalar_project(p, p.axes[k]).hi);
        }
    }
}

TEST(ShaftPolytopeLanes, BoxesAreSeparatedExactlyWhereTheFormulaSaysSo) {
    std::mt19937 rng(12);
    int separated = 0, met = 0;
    for (int trial = 0; trial < 4000; ++trial) {
        const ShaftPolytope p = random_polytope(rng);
        dmat3 linear(1.0);
        dvec3 offset(0.0);
        if (trial % 2) {  // an instance's map: rotation, scale and shear, with a translation
            for (int c = 0; c < 3; ++c) linear[c] = random_dvec(rng, 2.0);
            offset = random_dvec(rng, 20.0);
        }
        ObjectAxes axes;
        object_axes(p, linear, offset, axes);
        const dmat3 inverse = glm::inverse(linear);
        for (int b = 0; b < 8; ++b) {
            // Near one of the polytope's vertices (in the instance's object space), or anywhere.
            const dvec3 near = inverse * (p.vertices[b % p.vertex_count] - offset);
            const vec3 lo(b < 6 ? near + random_dvec(rng, 4.0) : random_dvec(rng, 60.0));
            const Bounds3 box{lo, lo + glm::abs(vec3(random_dvec(rng, 8.0)))};
            for (const double gap : {0.0, 1e-3, 2.0}) {
                const bool expected = scalar_separated_box(p, box, linear, offset, gap);
                ASSERT_EQ(separated_box(axes, box, gap), expected) << "trial " << trial << " gap " << gap;
                (expected ? separated : met) += 1;
            }
        }
    }
    EXPECT_GT(separated, 1000);  // both answers are exercised
    EXPECT_GT(met, 1000);
}

// separated()'s axes one at a time: the polytope's face axes, the triangle's normal, and the cross
// products of the polytope's edges with the triangle's (sines below 1e-9 skipped).
bool scalar_separated(const ShaftPolytope& p, const std::array<dvec3, 3>& t, double gap) {
    auto triangle_on = [&](const dvec3& a) {
        const double d0 = glm::dot(t[0], a), d1 = glm::dot(t[1], a), d2 = glm::dot(t[2], a);
        return Interval{std::min({d0, d1, d2}), std::max({d0, d1, d2})};
    };
    for (int k = 0; k < p.axis_count; ++k)
        if (scalar_apart(p.extent[k], triangle_on(p.axes[k]), gap)) return true;
    auto apart_on = [&](const dvec3& a, const dvec3& b) {
        const dvec3 c = glm::cross(a, b);
        const double len = glm::length(c);
        return len > 1e-9 && scalar_apart(scalar_project(p, c / len), triangle_on(c / len), gap);
    };
    auto unit = [](const dvec3& v) { return v / glm::length(v); };
    const dvec3 e[3] = {unit(t[1] - t[0]), unit(t[2] - t[1]), unit(t[0] - t[2])};
    if (apart_on(e[0], e[1])) return true;
    for (int i = 0; i < p.edge_count; ++i)
        for (const dvec3& edge : e)
            if (apart_on(p.edges[i], edge)) return true;
    return false;
}

TEST(ShaftPolytopeLanes, TrianglesAreSeparatedExactlyWhereTheFormulaSaysSo) {
    std::mt19937 rng(13);
    int separated_count = 0, met = 0;
    for (int trial = 0; trial < 4000; ++trial) {
        const ShaftPolytope p = random_polytope(rng);
        const dvec3 c = trial % 2 ? p.vertices[0] : random_dvec(rng, 60.0);
        const std::array<dvec3, 3> t{c + random_dvec(rng, 4.0), c + random_dvec(rng, 4.0), c + random_dvec(rng, 4.0)};
        for (const double gap : {0.0, 0.5}) {
            const bool expected = scalar_separated(p, t, gap);
            ASSERT_EQ(separated(p, t, gap), expected) << "trial " << trial << " gap " << gap;
            (expected ? separated_count : met) += 1;
        }
    }
    EXPECT_GT(separated_count, 1000);
    EXPECT_GT(met, 1000);
}

}  // namespace
}  // namespace celbound
