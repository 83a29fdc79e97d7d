#include "celbound/light.hpp"

#include "celbound/errors.hpp"

#include <cmath>

namespace celbound {

namespace {

void require(bool ok, const char* what) {
    if (!ok) throw InvalidArgument(std::string("light: ") + what);
}

}  // namespace

Light validated(Light light) {
    require(finite_non_negative(light.color), "color must be finite and non-negative");
    require(std::isfinite(light.energy) && light.energy >= 0.0f, "energy must be finite and non-negative");
    require(all_finite(light.position), "position must be finite");
    require(all_finite(light.direction) && light.direction != vec3(0.0f), "direction must be finite and non-zero");
    light.direction = unit_vector(light.direction, vec3(0.0f, 0.0f, -1.0f));
    require(std::isfinite(light.angle) && light.angle >= 0.0f && light.angle <= kPi, "angle must lie in [0, pi]");
    require(std::isfinite(light.radius) && light.radius >= 0.0f, "radius must be finite and non-negative");
    require(std::isfinite(light.spot_size) && light.spot_size > 0.0f && light.spot_size <= kPi,
            "spot_size must lie in (0, pi]");
    require(std::isfinite(light.spot_blend) && light.spot_blend >= 0.0f && light.spot_blend <= 1.0f,
            "spot_blend must lie in [0, 1]");
    require(std::isfinite(light.size_x) && light.size_x >= 0.0f && std::isfinite(light.size_y) &&
                light.size_y >= 0.0f,
            "size must be finite and non-negative");
    return light;
}

float spot_factor(const Light& light, float cos_to_axis) {
    // Cycles 4.x: smoothstep((cos − cos_half) / ((1 − cos_half) · blend)), a hard edge when blend is 0.
    const float cos_half = std::cos(0.5f * light.spot_size);
    if (cos_to_axis <= cos_half) return 0.0f;
    const float spread = (1.0f - cos_half) * light.spot_blend;
    if (spread <= 0.0f) return 1.0f;
    const float f = std::min(1.0f, (cos_to_axis - cos_half) / spread);
    return f * f * (3.0f - 2.0f * f);
}

LightSample sample_light(const Light& light, const vec3& point) {
    const float power = light.energy * luminance(light.color);
    LightSample s;
    if (light.type == LightType::Sun) {
        s.to_light = -light.direction;
        s.distance = kInfinity;
        s.irradiance = power;
        return s;
    }
    const vec3 offset = light.position - point;
    const float d2 = glm::dot(offset, offset);
    if (!(d2 > 0.0f)) {
        s.irradiance = 0.0f;  // a point on the light itself receives no defined direction
        s.distance = 0.0f;
        return s;
    }
    const float d = std::sqrt(d2);
    s.to_light = offset / d;
    s.distance = d;
    switch (light.type) {
        case LightType::Point:
            s.irradiance = power / (4.0f * kPi * d2);
            break;
        case LightType::Spot:
            s.irradiance = power / (4.0f * kPi * d2) * spot_factor(light, glm::dot(light.direction, -s.to_light));
            break;
        case LightType::Area: {
            // As Cycles (measured against Cycles 4.5 by tests/blender/test_light_units.py): seen from a
            // distance, an area light of power P delivers P · cos θ_light / (π d²), one-sided along its
            // direction.
            const float cos_light = glm::dot(light.direction, -s.to_light);
            s.irradiance = cos_light > 0.0f ? power * cos_light / (kPi * d2) : 0.0f;
            break;
        }
        case LightType::Sun:
            break;
    }
    return s;
}

}  // namespace celbound
