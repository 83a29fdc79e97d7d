// Small value types of 3D geometry: boxes and rays, with the math in free functions beside them.
#pragma once

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

namespace celbound {

using glm::mat3;
using glm::mat4;
using glm::uvec3;
using glm::vec2;
using glm::vec3;
using glm::vec4;

inline constexpr float kInfinity = std::numeric_limits<float>::infinity();
inline constexpr float kPi = 3.14159265358979323846f;
inline constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
inline constexpr std::uint32_t kInvalidIndex = 0xffffffffu;

// Axis-aligned box. The default box is empty (lo > hi), so growing it by anything gives that thing.
struct Bounds3 {
    vec3 lo{kInfinity};
    vec3 hi{-kInfinity};
};

inline void grow(Bounds3& b, const vec3& p) {
    b.lo = glm::min(b.lo, p);
    b.hi = glm::max(b.hi, p);
}

inline void grow(Bounds3& b, const Bounds3& other) {
    b.lo = glm::min(b.lo, other.lo);
    b.hi = glm::max(b.hi, other.hi);
}

inline bool is_empty(const Bounds3& b) { return !(b.lo.x <= b.hi.x && b.lo.y <= b.hi.y && b.lo.z <= b.hi.z); }

inline vec3 centre(const Bounds3& b) { return 0.5f * (b.lo + b.hi); }

inline vec3 extent(const Bounds3& b) { return glm::max(b.hi - b.lo, vec3(0.0f)); }

// Half the surface area: the SAH only ever compares areas, so the factor 2 is dropped.
inline float half_area(const Bounds3& b) {
    if (is_empty(b)) return 0.0f;
    const vec3 e = b.hi - b.lo;
    return e.x * e.y + e.y * e.z + e.z * e.x;
}

// The box of `b` after an affine transform (the box of its eight transformed corners).
Bounds3 transform_bounds(const mat4& m, const Bounds3& b);

// A ray with the reciprocal direction precomputed for slab tests. Valid hits have t in (t_min, t_max).
struct Ray {
    vec3 origin{0.0f};
    vec3 direction{0.0f, 0.0f, -1.0f};
    float t_min = 0.0f;
    float t_max = kInfinity;
};

inline vec3 safe_reciprocal(const vec3& d) {
    // A zero component, or one so small that its reciprocal overflows, becomes a huge finite value of the
    // right sign: slab tests never see 0 * inf (no NaN), and their distances are monotone in the box's
    // planes, which the closest-hit rule relies on (hit_order.hpp).
    constexpr float big = 1e30f;
    auto rcp = [](float x) {
        const float r = 1.0f / x;
        return std::isfinite(r) ? r : (std::signbit(x) ? -big : big);
    };
    return {rcp(d.x), rcp(d.y), rcp(d.z)};
}

inline bool all_finite(const vec2& v) { return std::isfinite(v.x) && std::isfinite(v.y); }
inline bool all_finite(const vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

// A valid colour: every component finite and at least 0.
inline bool finite_non_negative(const vec3& c) { return all_finite(c) && c.x >= 0.0f && c.y >= 0.0f && c.z >= 0.0f; }

// The unit vector along v, for any finite v: it is first divided by its largest component, so that
// squaring cannot overflow or underflow float (glm::normalize of a vector longer than ~1.8e19 gives 0).
// Returns `fallback` for a zero or non-finite v.
inline vec3 unit_vector(const vec3& v, const vec3& fallback) {
    const float m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
    if (!(m > 0.0f) || !std::isfinite(m)) return fallback;
    const vec3 s = v / m;
    return s / std::sqrt(glm::dot(s, s));
}

inline float luminance(const vec3& rgb) { return 0.2126f * rgb.x + 0.7152f * rgb.y + 0.0722f * rgb.z; }

// An orthonormal basis around a unit vector n (Duff et al. 2017, "Building an orthonormal basis, revisited").
inline void orthonormal_basis(const vec3& n, vec3& t, vec3& b) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float c = n.x * n.y * a;
    t = vec3(1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x);
    b = vec3(c, sign + n.y * n.y * a, -n.y);
}

}  // namespace celbound
