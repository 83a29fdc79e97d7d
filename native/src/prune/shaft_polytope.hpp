// The convex polytope that holds every shadow ray segment of one receiver triangle towards one light
// (shaft.cpp builds it), and its separating-axis tests against triangles and boxes, in double precision.
// "Separated" is only ever said with a clear gap: on some axis the two projections lie more than `gap`
// apart, so that the polytope grown by any ball of radius `gap` still misses the other shape.
// A private header of the library.
#pragma once

#include "celbound/geometry.hpp"

#include <array>
#include <cstdint>

namespace celbound {

using dvec3 = glm::dvec3;
using dmat3 = glm::dmat3;

struct Interval {
    double lo = 0.0;
    double hi = 0.0;
};

// n rounded up to an even count: the lanes below take two values at a time.
constexpr int round_up_to_pair(int n) { return (n + 1) / 2 * 2; }

// conv(vertices); its edges are parallel to `edges`, so the cross products of pairs of edges hold every
// face normal. The face axes (unit, with the polytope's interval on each) are those cross products plus
// the three coordinate axes (the polytope's box).
struct ShaftPolytope {
    static constexpr int kMaxVertices = 12;
    static constexpr int kMaxEdges = 7;
    static constexpr int kMaxAxes = kMaxEdges * (kMaxEdges - 1) / 2 + 3;

    std::array<dvec3, kMaxVertices> vertices{};
    int vertex_count = 0;
    std::array<dvec3, kMaxEdges> edges{};  // unit directions
    int edge_count = 0;
    std::array<dvec3, kMaxAxes> axes{};
    std::array<Interval, kMaxAxes> extent{};
    int axis_count = 0;
    // The vertices again, coordinate by coordinate, an even count of them (the last repeated where the
    // count is odd), so that project() takes two at a time; finish() fills them.
    alignas(16) std::array<double, kMaxVertices> vx{}, vy{}, vz{};
    int paired_count = 0;
    // The face axes and their extents the same way (padded with a zero axis on which the polytope spans
    // everything), for separated() to test two at a time.
    static constexpr int kPaddedAxes = round_up_to_pair(kMaxAxes);
    alignas(16) std::array<double, kPaddedAxes> axis_x{}, axis_y{}, axis_z{}, extent_lo{}, extent_hi{};
    int paired_axes = 0;

    void add_vertex(const dvec3& v) { vertices[vertex_count++] = v; }
    void add_edge(const dvec3& d);  // skipped when zero or non-finite
    // Computes the face axes and the extent on each; call after the vertices and edges are in.
    void finish();
    // The vertices' extent along `axis`: each vertex's dot product summed x, y, z in that order, whatever
    // lanes compute it, so the same bits as glm::dot.
    Interval project(const dvec3& axis) const;
};

// True when some axis separates the triangle from the polytope by more than `gap`. Axes: the polytope's
// face axes, the triangle's normal, and the cross products of polytope edges with triangle edges (the
// complete set for two convex polytopes, so a triangle clear of the polytope by more than gap along its
// best axis is found separated; degenerate triangles are tested on the axes that remain).
bool separated(const ShaftPolytope& shaft, const std::array<dvec3, 3>& triangle, double gap);

// The polytope's face axes taken to one instance's object space once, for the boxes of its BVH (each world
// axis a becomes the object-space axis b = linearᵀ·a, shifted by a·offset: no inverse is needed), laid out
// axis by axis in arrays (padded with axes that never separate) so that separated_box tests two at a time.
struct ObjectAxes {
    static constexpr int kPadded = ShaftPolytope::kPaddedAxes;
    alignas(16) std::array<double, kPadded> bx{}, by{}, bz{};  // b
    alignas(16) std::array<double, kPadded> ax{}, ay{}, az{};  // |b|
    alignas(16) std::array<double, kPadded> shift{}, lo{}, hi{};  // a·offset; the polytope's extent on a
    int count = 0;  // the polytope's paired_axes
};
void object_axes(const ShaftPolytope& shaft, const dmat3& linear, const dvec3& offset, ObjectAxes& out);

// True when one of the polytope's face axes separates the instance's object-space box by more than `gap`.
// Each axis's projection is computed as (b·c + shift) ± (|b|·h)(1 + 1e-12), c and h the box's centre and
// half extent, the dot products summed x, y, z in that order: the same operations whatever lanes run them.
bool separated_box(const ObjectAxes& axes, const Bounds3& box, double gap);

}  // namespace celbound
