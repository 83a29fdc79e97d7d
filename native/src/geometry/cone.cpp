#include "celbound/cone.hpp"

#include <cmath>

namespace celbound {

NormalCone merge(const NormalCone& a, const NormalCone& b) {
    if (a.is_empty()) return b;
    if (b.is_empty()) return a;
    if (a.half_angle >= kPi || b.half_angle >= kPi) return NormalCone{a.axis, kPi};
    const float between = angle_between(a.axis, b.axis);
    // One holds the other.
    if (std::min(between + b.half_angle, kPi) <= a.half_angle) return a;
    if (std::min(between + a.half_angle, kPi) <= b.half_angle) return b;
    const float spread = 0.5f * (a.half_angle + between + b.half_angle);
    if (spread >= kPi) return NormalCone{a.axis, kPi};
    // Turn a's axis towards b's by (spread − a.half_angle).
    const float turn = spread - a.half_angle;
    vec3 w = glm::cross(a.axis, b.axis);
    const float wl = glm::length(w);
    if (!(wl > 1e-12f)) {
        // Axes parallel or opposite: opposite axes with no containment cover everything useful.
        return NormalCone{a.axis, kPi};
    }
    w /= wl;
    // Rodrigues' rotation of a.axis about w by `turn`.
    const vec3 axis = a.axis * std::cos(turn) + glm::cross(w, a.axis) * std::sin(turn) +
                      w * glm::dot(w, a.axis) * (1.0f - std::cos(turn));
    // A small safety margin: the merged cone must hold both in float as well.
    return NormalCone{unit_vector(axis, a.axis), std::min(kPi, spread + 1e-5f)};
}

float condition_number(const mat3& m) {
    // Singular values from the eigenvalues of mᵀm (symmetric 3x3), by the closed-form trigonometric method.
    const glm::dmat3 a = glm::transpose(glm::dmat3(m)) * glm::dmat3(m);
    const double p1 = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
    const double q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    double e_max, e_min;
    if (p1 == 0.0) {
        e_max = std::max({a[0][0], a[1][1], a[2][2]});
        e_min = std::min({a[0][0], a[1][1], a[2][2]});
    } else {
        const double p2 = (a[0][0] - q) * (a[0][0] - q) + (a[1][1] - q) * (a[1][1] - q) +
                          (a[2][2] - q) * (a[2][2] - q) + 2.0 * p1;
        const double p = std::sqrt(p2 / 6.0);
        const glm::dmat3 b = (a - q * glm::dmat3(1.0)) * (1.0 / p);
        const double r = std::clamp(glm::determinant(b) / 2.0, -1.0, 1.0);
        const double phi = std::acos(r) / 3.0;
        e_max = q + 2.0 * p * std::cos(phi);
        e_min = q + 2.0 * p * std::cos(phi + 2.0 * 3.14159265358979323846 / 3.0);
    }
    if (!(e_min > 0.0)) return kInfinity;
    // A little extra for the rounding of the eigenvalue computation.
    return static_cast<float>(std::sqrt(e_max / e_min) * (1.0 + 1e-6));
}

NormalCone transform_cone(const mat3& m, float kappa, const NormalCone& cone) {
    if (cone.is_empty()) return cone;
    const vec3 zero(0.0f);
    const vec3 axis = unit_vector(m * cone.axis, zero);
    if (axis == zero || !std::isfinite(kappa) || cone.half_angle >= 0.5f * kPi) return NormalCone{cone.axis, kPi};
    const float s = std::sin(cone.half_angle);
    if (kappa * std::tan(cone.half_angle) >= 1.0f) return NormalCone{axis, kPi};
    return NormalCone{axis, std::min(kPi, std::asin(std::min(1.0f, kappa * s)) + 1e-5f)};
}

}  // namespace celbound
