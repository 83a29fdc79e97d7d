#include "celbound/light.hpp"

#include "celbound/errors.hpp"

#include <algorithm>
#include <cmath>

namespace celbound {

namespace {

constexpr double kPiD = 3.14159265358979323846;

// Disks and ellipses integrate over a regular polygon of equal area: at least kRimEdges edges, more
// near the rim (the polygon's error there grows as (edge length / distance to the rim)²), at most kMaxRimEdges.
constexpr int kRimEdges = 64;
constexpr int kMaxRimEdges = 1024;

// The radius scale that gives a regular n-gon the area of the circle it replaces.
double equal_area_scale(int n) {
    const double step = 2.0 * kPiD / n;
    return std::sqrt(step / std::sin(step));
}

// A light whose bounding radius is under this fraction of its distance is integrated by its centre alone.
constexpr double kFarFieldRatio = 1e-4;

bool is_round(const Light& light) { return light.shape == AreaShape::Disk || light.shape == AreaShape::Ellipse; }

// Half extents of the shape along the light's local X and Y.
glm::dvec2 half_extents(const Light& light) {
    const double sx = light.size_x;
    const double sy = light.shape == AreaShape::Square || light.shape == AreaShape::Disk ? sx : light.size_y;
    return {0.5 * sx, 0.5 * sy};
}

// ∫ n·ω dω over the polygon `corner(i)`, i < count (vertices relative to the shaded point), clipped to
// n·ω ≥ 0: Lambert's formula Σ_edges γ_e (n · ê), ê the unit normal of the edge's plane through the point,
// on the polygon Sutherland–Hodgman clips against the plane n·x = 0 (streamed edge by edge: a convex polygon
// leaves and re-enters the half-space at most once, and the horizon edge closes it).
template <class Corner>
double clipped_lambert(const Corner& corner, int count, const glm::dvec3& n) {
    double sum = 0.0;
    auto edge = [&](const glm::dvec3& a, const glm::dvec3& b) {
        const glm::dvec3 c = glm::cross(a, b);
        const double len = glm::length(c);
        if (len > 0.0) sum += std::atan2(len, glm::dot(a, b)) * glm::dot(c, n) / len;
    };
    glm::dvec3 exit{0.0}, entry{0.0};
    bool exited = false, entered = false;
    glm::dvec3 a = corner(count - 1);
    double sa = glm::dot(a, n);
    for (int i = 0; i < count; ++i) {
        const glm::dvec3 b = corner(i);
        const double sb = glm::dot(b, n);
        if (sa >= 0.0 && sb >= 0.0) {
            edge(a, b);
        } else if (sa >= 0.0) {
            exit = a + (b - a) * (sa / (sa - sb));
            exited = true;
            edge(a, exit);
        } else if (sb >= 0.0) {
            entry = a + (b - a) * (sa / (sa - sb));
            entered = true;
            edge(entry, b);
        }
        a = b;
        sa = sb;
    }
    if (exited && entered) edge(exit, entry);
    return 0.5 * std::abs(sum);
}

void require(bool ok, const char* what) {
    if (!ok) throw InvalidArgument(std::string("light: ") + what);
}

}  // namespace

Light validated(Light light) {
    require(finite_non_negative(light.color), "color must be finite and non-negative");
    require(std::isfinite(light.energy) && light.energy >= 0.0f, "energy must be finite and non-negative");
    require(std::isfinite(light.energy * luminance(light.color)),
            "energy times the colour's luminance must be finite (within float's range)");
    require(all_finite(light.position), "position must be finite");
    require(all_finite(light.direction) && light.direction != vec3(0.0f), "direction must be finite and non-zero");
    light.direction = unit_vector(light.direction, vec3(0.0f, 0.0f, -1.0f));
    require(all_finite(light.axis_x), "axis_x must be finite");
    {
        // The area light's local X, made perpendicular to its direction (any perpendicular when parallel).
        const vec3 x = light.axis_x - light.direction * glm::dot(light.axis_x, light.direction);
        if (glm::dot(x, x) > 1e-12f) {
            light.axis_x = glm::normalize(x);
        } else {
            vec3 t, b;
            orthonormal_basis(light.direction, t, b);
            light.axis_x = t;
        }
    }
    require(std::isfinite(light.angle) && light.angle >= 0.0f && light.angle <= kPi, "angle must lie in [0, pi]");
    require(std::isfinite(light.radius) && light.radius >= 0.0f, "radius must be finite and non-negative");
    require(std::isfinite(light.spot_size) && light.spot_size > 0.0f && light.spot_size <= kPi,
            "spot_size must lie in (0, pi]");
    require(std::isfinite(light.spot_blend) && light.spot_blend >= 0.0f && light.spot_blend <= 1.0f,
            "spot_blend must lie in [0, 1]");
    require(all_finite(light.spot_scale) && light.spot_scale.x > 0.0f && light.spot_scale.y > 0.0f &&
                light.spot_scale.z > 0.0f,
            "spot_scale must be finite and positive");
    require(std::isfinite(light.size_x) && light.size_x >= 0.0f && std::isfinite(light.size_y) &&
                light.size_y >= 0.0f,
            "size must be finite and non-negative");
    return light;
}

float spot_cosine(const Light& light, const vec3& from_light) {
    const float cos_to_axis = glm::dot(light.direction, from_light);
    const vec3& scale = light.spot_scale;
    if (scale.x == scale.z && scale.y == scale.z) return cos_to_axis;
    // In double: scales of any positive float ratio divide without overflow.
    const glm::dvec3 d(light.direction), x(light.axis_x), ray(from_light);
    const glm::dvec3 y = glm::cross(-d, x);  // the light's local Y: Z × X with Z = -direction
    const glm::dvec3 local(glm::dot(x, ray) / scale.x, glm::dot(y, ray) / scale.y, glm::dot(d, ray) / scale.z);
    const double length = glm::length(local);
    return length > 0.0 ? static_cast<float>(local.z / length) : 0.0f;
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
            s.irradiance = power / (4.0f * kPi * d2) * spot_factor(light, spot_cosine(light, -s.to_light));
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

double area_of(const Light& light) {
    const glm::dvec2 h = half_extents(light);
    return is_round(light) ? kPiD * h.x * h.y : 4.0 * h.x * h.y;
}

double area_radiance(const Light& light) {
    const double a = area_of(light);
    return a > 0.0 ? static_cast<double>(light.energy) * luminance(light.color) / (kPiD * a) : 0.0;
}

double area_bounding_radius(const Light& light) {
    const glm::dvec2 h = half_extents(light);
    const double r = is_round(light) ? std::max(h.x, h.y) * equal_area_scale(kRimEdges) : glm::length(h);
    return r * (1.0 + 1e-6);
}

float light_term_value(const Light& light, const LightSample& sample, const vec3& point, const vec3& normal) {
    if (light.type != LightType::Area || !(area_of(light) > 0.0)) {
        const float cos_theta = glm::dot(normal, sample.to_light);
        return cos_theta > 0.0f && sample.irradiance > 0.0f ? cos_theta * sample.irradiance : 0.0f;
    }
    const glm::dvec3 dir(light.direction), x_axis(light.axis_x);
    const glm::dvec3 y_axis = glm::cross(-dir, x_axis);  // the light's local Y: Z × X with Z = -direction
    const glm::dvec3 centre = glm::dvec3(light.position) - glm::dvec3(point);
    const double height = -glm::dot(centre, dir);  // the point's distance in front of the light's plane
    if (!(height > 0.0)) return 0.0f;                // one-sided: behind or on the plane, no light
    const glm::dvec2 h = half_extents(light);
    const glm::dvec3 n(normal);
    const double d = glm::length(centre);
    if (area_bounding_radius(light) < kFarFieldRatio * d) {
        // Far away for its size: the light's centre alone, A · max(0, n·ω) · cos θ_light / d², one of the
        // values the integrand times A takes over the polygon (so inside the node bounds, which bound it at
        // every light point), within (reach / d)² ≤ 1e-8 of the integral. Lambert's sum would cancel there:
        // its edge terms are of order reach / d and their sum of order (reach / d)², so double rounding
        // left a relative error of about 1e-16 · (d / reach)² (size 1e-8 at 5 m: none of the value left).
        const double cos_n = std::max(0.0, glm::dot(n, centre) / d);
        return static_cast<float>(area_radiance(light) * area_of(light) * cos_n * (height / d) / (d * d));
    }
    double integral = 0.0;
    if (!is_round(light)) {
        const auto corner = [&](int i) {
            const double sx = (i == 0 || i == 3) ? -h.x : h.x;
            const double sy = i < 2 ? -h.y : h.y;
            return centre + x_axis * sx + y_axis * sy;
        };
        integral = clipped_lambert(corner, 4, n);
    } else {
        // How close the point is to the rim, in the light's frame, picks the edge count.
        const double u = -glm::dot(centre, x_axis) / h.x, v = -glm::dot(centre, y_axis) / h.y;
        const double r_min = std::min(h.x, h.y);
        const double rim = std::hypot(height, (std::sqrt(u * u + v * v) - 1.0) * r_min);
        const double wanted = std::ceil(kRimEdges * 0.05 * r_min / std::max(rim, 1e-30));
        const int count = static_cast<int>(std::clamp<double>(wanted, kRimEdges, kMaxRimEdges));
        const double k = equal_area_scale(count), step = 2.0 * kPiD / count;
        const auto corner = [&](int i) {
            const double t = step * i;
            return centre + x_axis * (k * h.x * std::cos(t)) + y_axis * (k * h.y * std::sin(t));
        };
        integral = clipped_lambert(corner, count, n);
    }
    return static_cast<float>(area_radiance(light) * integral);
}

}  // namespace celbound
