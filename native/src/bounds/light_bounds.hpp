// Conservative bounds of what a light delivers to every point of a region (a box whose normals lie in a
// cone): the interval of max(0, n·l)·E over all points and normals, before shadowing (docs/pruning.md,
// "Why the band is the same, bit for bit").
#pragma once

#include "celbound/cone.hpp"
#include "celbound/light.hpp"

namespace celbound {

struct Interval {
    double lo = 0.0;
    double hi = 0.0;
};

// Angles from a box to a point: the direction from the box's bounding sphere towards `p` (or the reverse),
// as an axis and a half-angle holding every direction between p and a point of the box.
struct DirectionSpread {
    vec3 axis{0.0f, 0.0f, 1.0f};
    float half_angle = kPi;  // π when p lies inside the bounding sphere
};

DirectionSpread directions_to_point(const Bounds3& box, const vec3& p);

// Squared distances from p to the nearest and farthest points of the box.
Interval squared_distance_range(const Bounds3& box, const vec3& p);

// The range of cos(angle between a normal in `cone` and a direction within `spread` of `direction`).
Interval cosine_range(const NormalCone& cone, const vec3& direction, float spread);

// The interval of max(0, n·l)·E (E as sample_light computes it) over the region. Exact arithmetic; callers
// widen it for float rounding.
Interval light_term_bounds(const Light& light, const Bounds3& box, const NormalCone& cone);

// The largest irradiance E the light delivers anywhere at least `min_distance` away (∞ for 0).
double max_irradiance(const Light& light, double min_distance);

}  // namespace celbound
