// Lights in Blender's units and conventions, and the irradiance each delivers to a point.
#pragma once

#include "celbound/geometry.hpp"

namespace celbound {

enum class LightType { Sun, Point, Spot, Area };
enum class AreaShape { Square, Rectangle, Disk, Ellipse };

struct Light {
    LightType type = LightType::Sun;
    vec3 color{1.0f};
    float energy = 1.0f;               // sun: strength in W/m²; point, spot, area: power in W
    vec3 position{0.0f};               // point, spot, area
    vec3 direction{0.0f, 0.0f, -1.0f};  // where the light points (the light object's -Z axis), unit length
    float angle = 0.0f;                // sun: angular diameter in radians
    float radius = 0.0f;               // point, spot: radius of the emitting sphere
    float spot_size = 0.785398f;       // spot: full cone angle in radians
    float spot_blend = 0.15f;          // spot: softness of the cone edge, 0..1
    AreaShape shape = AreaShape::Square;
    float size_x = 1.0f;  // area: size along the light's local X (diameter for disks)
    float size_y = 1.0f;  // area: size along local Y (Rectangle and Ellipse only)
    vec3 axis_x{1.0f, 0.0f, 0.0f};  // area, spot: the light object's local X axis (validated: unit, ⟂ direction)
    vec3 spot_scale{1.0f};          // spot: the object's scale along its local X, Y, Z (its cone follows it)
    bool cast_shadows = true;  // false: nothing shadows this light (no shadow rays towards it)
};

// Checks the ranges and normalises the direction; throws InvalidArgument naming the field.
Light validated(Light light);

// What a light delivers to a point: the unit direction towards the light, the distance to it (infinite for
// a sun) and the scalar irradiance at normal incidence `E` (W/m², the light colour taken by its luminance),
// so that the lighting term of the shading model is `max(0, n·to_light) · irradiance / π`.
struct LightSample {
    vec3 to_light{0.0f, 0.0f, 1.0f};
    float distance = kInfinity;
    float irradiance = 0.0f;
};

LightSample sample_light(const Light& light, const vec3& point);

// The light's unshadowed term at a point with unit normal `normal`: ∫ max(0, n·ω) L(ω) dω (W/m², colour by
// luminance), the value the shading model divides by π. Sun, point and spot: max(0, n·to_light)·irradiance
// of `sample` (sample_light at `point`). Area lights: the exact integral over the emitting polygon clipped
// to the normal's hemisphere (Lambert's formula, in double), so the term is exact for large and close
// lights; disks and ellipses are equal-area polygons whose edge count grows near the rim (< 0.1% error,
// test_light.cpp).
float light_term_value(const Light& light, const LightSample& sample, const vec3& point, const vec3& normal);

// Area lights: the emitted radiance P/(π·A) (luminance), the true area A of the shape and the radius of a
// sphere about `position` holding every point of the polygon light_term_value integrates over.
double area_radiance(const Light& light);
double area_of(const Light& light);
double area_bounding_radius(const Light& light);

// The cosine the spot's cone is compared against, for the unit direction from the light to a point: as
// Cycles, the direction taken into the light's frame (axis_x, its Y, -direction) divided by spot_scale and
// normalised, its component along the axis. A uniform scale leaves the plain cosine to the axis (the same
// bits); a non-uniform one makes the lit cone elliptical.
float spot_cosine(const Light& light, const vec3& from_light);

// The spot cone factor for the (scaled) cosine between the spot's axis and the direction to the point:
// non-decreasing in it.
float spot_factor(const Light& light, float cos_to_axis);

}  // namespace celbound
