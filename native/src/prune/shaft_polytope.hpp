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

    void add_vertex(const dvec3& v) { vertices[vertex_count++] = v; }
    void add_edge(const dvec3& d);  // skipped when zero or non-finite
    // Computes the face axes and the extent on each; call after the vertices and edges are in.
    void finish();
    Interval project(const dvec3& axis) const;
};

// True when some axis separates the triangle from the polytope by more than `gap`. Axes: the polytope's
// face axes, the triangle's normal, and the cross products of polytope edges with triangle edges (the
// complete set for two convex polytopes, so a triangle clear of the polytope by more than gap along its
// best axis is found separated; degenerate triangles are tested on the axes that remain).
bool separated(const ShaftPolytope& shaft, const std::array<dvec3, 3>& triangle, double gap);

// A box of an instance's mesh BVH, in object space, with the instance's affine map x ↦ linear·x + offset.
// True when one of the polytope's face axes separates the mapped box by more than `gap` (each world axis a
// becomes the object-space axis linearᵀ·a, shifted by a·offset: no inverse is needed).
bool separated_box(const ShaftPolytope& shaft, const Bounds3& box, const dmat3& linear, const dvec3& offset,
                   double gap);

// The polytope's face axes taken to one instance's object space once (linearᵀ·a and a·offset per axis),
// for the boxes of its BVH: separated_box(shaft, axes, box, gap) decides exactly as
// separated_box(shaft, box, linear, offset, gap), the same operations, without redoing the transform per box.
struct ObjectAxes {
    std::array<dvec3, ShaftPolytope::kMaxAxes> b{};
    std::array<double, ShaftPolytope::kMaxAxes> shift{};
};
void object_axes(const ShaftPolytope& shaft, const dmat3& linear, const dvec3& offset, ObjectAxes& out);
bool separated_box(const ShaftPolytope& shaft, const ObjectAxes& axes, const Bounds3& box, double gap);

}  // namespace celbound
