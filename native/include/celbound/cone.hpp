// Cones of directions (axis, half-angle): the normals under a hierarchy node lie in one.
#pragma once

#include "celbound/geometry.hpp"

namespace celbound {

// half_angle in [0, π]; π means "any direction" (the axis is then meaningless). The default cone is empty.
struct NormalCone {
    vec3 axis{0.0f, 0.0f, 1.0f};
    float half_angle = -1.0f;  // < 0: empty
    bool is_empty() const { return half_angle < 0.0f; }
};

inline float angle_between(const vec3& a, const vec3& b) {
    // atan2 of |a×b| and a·b is accurate at all angles, unlike acos of the dot product near 0 and π.
    return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

// The smallest cone holding both (Barequet and Elber's merge, as in pbrt-v4's DirectionCone Union).
NormalCone merge(const NormalCone& a, const NormalCone& b);

// The cone holding one direction (unit length).
inline NormalCone cone_of(const vec3& direction) { return NormalCone{direction, 0.0f}; }

// A conservative image of the cone under the normal matrix `m` (inverse transpose of a linear map), for
// normals that are renormalised after the transform: the angle to the axis grows at most to
// asin(κ·sin θ) with κ the condition number of m, as long as κ·tan θ < 1; beyond that, any direction.
NormalCone transform_cone(const mat3& m, float condition_number, const NormalCone& cone);

// σ_max / σ_min of a 3x3 matrix (∞ for a singular one).
float condition_number(const mat3& m);

}  // namespace celbound
