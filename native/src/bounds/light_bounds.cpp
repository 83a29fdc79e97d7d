#include "bounds/light_bounds.hpp"

#include <algorithm>
#include <cmath>

namespace celbound {

namespace {

// The per-pixel code computes cosines and irradiances in float: these margins keep the float values of
// every point of the region inside the bounds (float errors there are a few 1e-7, relative).
constexpr double kCosineMargin = 1e-5;
constexpr double kRelativeMargin = 1e-5;

Interval widened_cosines(const Interval& c) { return {c.lo - kCosineMargin, c.hi + kCosineMargin}; }

}  // namespace

DirectionSpread directions_to_point(const Bounds3& box, const vec3& p) {
    const vec3 c = centre(box);
    const float r = 0.5f * glm::length(box.hi - box.lo);
    const vec3 offset = p - c;
    const float d = glm::length(offset);
    // A small slack on the radius: the sphere must hold the box's corners in float as well.
    const float radius = r * (1.0f + 1e-5f) + 1e-7f * std::max(1.0f, d);
    if (!(d > radius)) return {};
    return DirectionSpread{offset / d, std::asin(std::min(1.0f, radius / d))};
}

Interval squared_distance_range(const Bounds3& box, const vec3& p) {
    const glm::dvec3 lo(box.lo), hi(box.hi), q(p);
    const glm::dvec3 nearest = glm::clamp(q, lo, hi);
    const glm::dvec3 far_corner(std::abs(q.x - lo.x) > std::abs(q.x - hi.x) ? lo.x : hi.x,
                                std::abs(q.y - lo.y) > std::abs(q.y - hi.y) ? lo.y : hi.y,
                                std::abs(q.z - lo.z) > std::abs(q.z - hi.z) ? lo.z : hi.z);
    const glm::dvec3 a = q - nearest, b = q - far_corner;
    return {glm::dot(a, a), glm::dot(b, b)};
}

Interval cosine_range(const NormalCone& cone, const vec3& direction, float spread) {
    if (cone.half_angle >= kPi || spread >= kPi) return {-1.0, 1.0};
    const double psi = angle_between(cone.axis, direction);
    const double widest = std::min<double>(kPi, psi + cone.half_angle + spread);
    const double narrowest = std::max(0.0, psi - cone.half_angle - spread);
    return {std::cos(widest), std::cos(narrowest)};
}

namespace {

// The spot's (or area light's) cosine between its axis and the direction from the light to box points.
Interval axis_cosine_range(const Light& light, const Bounds3& box) {
    const DirectionSpread towards_light = directions_to_point(box, light.position);
    if (towards_light.half_angle >= kPi) return {-1.0, 1.0};
    const double phi = angle_between(light.direction, -towards_light.axis);
    return {std::cos(std::min<double>(kPi, phi + towards_light.half_angle)),
            std::cos(std::max(0.0, phi - towards_light.half_angle))};
}

// The spot's scaled cosine (spot_cosine) over directions whose plain cosine to its axis lies in `c`. With
// k = scale_z / scale_x or scale_z / scale_y, it is c / sqrt(c² + k²(1 − c²)) for a k between the two: increasing
// in c, and in k decreasing where c > 0 and increasing where c < 0, so the ends come from the extreme k.
// Widened for the per-pixel rounding: its float frame is orthonormal to a few 1e-7, an error k² amplifies.
Interval spot_cosine_range(const Light& light, const Interval& c) {
    const vec3& s = light.spot_scale;
    if (s.x == s.z && s.y == s.z) return c;
    const double kx = static_cast<double>(s.z) / s.x, ky = static_cast<double>(s.z) / s.y;
    const double k_lo = std::min(kx, ky), k_hi = std::max(kx, ky);
    const auto scaled = [](double cos, double k) {
        cos = std::clamp(cos, -1.0, 1.0);
        return cos / std::sqrt(cos * cos + k * k * (1.0 - cos * cos));
    };
    const double margin = kCosineMargin * std::max(1.0, k_hi * k_hi);
    return {(c.lo >= 0.0 ? scaled(c.lo, k_hi) : scaled(c.lo, k_lo)) - margin,
            (c.hi >= 0.0 ? scaled(c.hi, k_lo) : scaled(c.hi, k_hi)) + margin};
}

// An area light of positive area (light_term_value integrates over its polygon): every direction from a
// box point to a light point lies within `spread` of the centres' axis (the two bounding spheres); the term
// ∫ max(0, n·ω) L dω = L ∫ max(0, cos θ) cos θ_light / r² dA lies between A·cos_lo·cos_light_lo / r_max² (no
// clipping when cos_lo > 0) and A·cos_hi·cos_light_hi / r_min², and never exceeds L·π (the hemisphere).
Interval area_term_bounds(const Light& light, const Bounds3& box, const NormalCone& cone) {
    const double radiance = area_radiance(light), area = area_of(light), reach = area_bounding_radius(light);
    const double cap = kPi * radiance * (1.0 + kRelativeMargin);
    const vec3 c = centre(box);
    const double r = 0.5 * glm::length(glm::dvec3(box.hi) - glm::dvec3(box.lo));
    const glm::dvec3 offset = glm::dvec3(light.position) - glm::dvec3(c);
    const double d = glm::length(offset);
    const double radius = r * (1.0 + 1e-5) + 1e-7 * std::max(1.0, d) + reach;
    if (!(d > radius)) return {0.0, cap};
    const vec3 axis(offset / d);
    const auto spread = static_cast<float>(std::min<double>(kPi, std::asin(std::min(1.0, radius / d)) * (1.0 + 1e-6)));
    const Interval cos_n = widened_cosines(cosine_range(cone, axis, spread));
    const double phi = angle_between(light.direction, -axis);
    const Interval cos_l = widened_cosines({std::cos(std::min<double>(kPi, phi + spread)),
                                            std::cos(std::max(0.0, phi - spread))});
    const Interval d2 = squared_distance_range(box, light.position);
    const double r_min = std::max(0.0, std::sqrt(d2.lo) - reach), r_max = std::sqrt(d2.hi) + reach;
    double hi = 0.0;
    if (cos_n.hi > 0.0 && cos_l.hi > 0.0)
        hi = r_min > 0.0 ? std::min(cap, radiance * area * std::min(1.0, cos_n.hi) * std::min(1.0, cos_l.hi) /
                                             (r_min * r_min) * (1.0 + kRelativeMargin))
                         : cap;
    const double lo = cos_n.lo > 0.0 && cos_l.lo > 0.0
                          ? radiance * area * cos_n.lo * cos_l.lo / (r_max * r_max) * (1.0 - kRelativeMargin)
                          : 0.0;
    return {std::min(lo, hi), hi};
}

}  // namespace

Interval light_term_bounds(const Light& light, const Bounds3& box, const NormalCone& cone) {
    const double power = static_cast<double>(light.energy) * luminance(light.color);
    if (!(power > 0.0)) return {0.0, 0.0};
    if (light.type == LightType::Area && area_of(light) > 0.0) return area_term_bounds(light, box, cone);
    if (light.type == LightType::Sun) {
        const Interval c = widened_cosines(cosine_range(cone, -light.direction, 0.0f));
        return {std::max(0.0, c.lo) * power * (1.0 - kRelativeMargin),
                std::max(0.0, c.hi) * power * (1.0 + kRelativeMargin)};
    }
    const DirectionSpread spread = directions_to_point(box, light.position);
    const Interval c = widened_cosines(cosine_range(cone, spread.axis, spread.half_angle));
    const Interval d2 = squared_distance_range(box, light.position);
    Interval e{0.0, kInfinity};
    switch (light.type) {
        case LightType::Point:
            e = {power / (4.0 * kPi * d2.hi), power / (4.0 * kPi * d2.lo)};
            break;
        case LightType::Spot: {
            const Interval a = spot_cosine_range(light, widened_cosines(axis_cosine_range(light, box)));
            // spot_factor is non-decreasing in the cosine.
            const double f_lo = spot_factor(light, static_cast<float>(std::max(-1.0, a.lo)));
            const double f_hi = spot_factor(light, static_cast<float>(std::min(1.0, a.hi)));
            e = {power / (4.0 * kPi * d2.hi) * f_lo, power / (4.0 * kPi * d2.lo) * f_hi};
            break;
        }
        case LightType::Area: {
            const Interval a = widened_cosines(axis_cosine_range(light, box));
            e = {power * std::max(0.0, a.lo) / (kPi * d2.hi), power * std::max(0.0, a.hi) / (kPi * d2.lo)};
            break;
        }
        case LightType::Sun:
            break;
    }
    // 0 · ∞ (a box touching the light, facing away) is 0: the term is clamped to zero there.
    const double lo = c.lo > 0.0 && e.lo > 0.0 ? c.lo * e.lo * (1.0 - kRelativeMargin) : 0.0;
    const double hi = c.hi > 0.0 && e.hi > 0.0 ? c.hi * e.hi * (1.0 + kRelativeMargin) : 0.0;
    return {lo, std::isnan(hi) ? kInfinity : hi};
}

double max_irradiance(const Light& light, double min_distance) {
    const double power = static_cast<double>(light.energy) * luminance(light.color);
    if (!(power > 0.0)) return 0.0;
    if (light.type == LightType::Sun) return power;
    if (!(min_distance > 0.0)) return kInfinity;
    if (light.type == LightType::Area && area_of(light) > 0.0) {
        // Seen from at least min_distance − reach from every point of the polygon: a solid angle of at most
        // A / r², and never more than the hemisphere's π.
        const double r = min_distance - area_bounding_radius(light);
        const double solid = r > 0.0 ? std::min<double>(kPi, area_of(light) / (r * r)) : kPi;
        return area_radiance(light) * solid * (1.0 + kRelativeMargin);
    }
    const double d2 = min_distance * min_distance;
    return light.type == LightType::Area ? power / (kPi * d2) : power / (4.0 * kPi * d2);
}

}  // namespace celbound
