// Deterministic random numbers keyed by (seed, pixel, sample), and cosine-weighted hemisphere directions.
#pragma once

#include "celbound/geometry.hpp"

#include <cstdint>

namespace celbound {

// PCG-style integer hash (Jarzynski and Olano, JCGT 2020): well mixed, stateless.
inline std::uint32_t pcg_hash(std::uint32_t v) {
    const std::uint32_t state = v * 747796405u + 2891336453u;
    const std::uint32_t word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

inline std::uint32_t sample_key(std::uint32_t seed, std::uint32_t x, std::uint32_t y, std::uint32_t sample) {
    return pcg_hash(seed ^ pcg_hash(x ^ pcg_hash(y ^ pcg_hash(sample))));
}

// A float in [0, 1) from the top 24 bits of a hash.
inline float unit_float(std::uint32_t bits) { return static_cast<float>(bits >> 8) * (1.0f / 16777216.0f); }

// The per-pixel random offset of a pixel's sample pattern (Cranley–Patterson rotation).
inline vec2 pixel_rotation(std::uint32_t seed, std::uint32_t x, std::uint32_t y) {
    const std::uint32_t key = sample_key(seed, x, y, 0u);
    return {unit_float(key), unit_float(pcg_hash(key))};
}

// Sample k of n: a stratified Fibonacci-lattice point, shifted by the pixel's rotation. Neighbouring pixels
// get decorrelated patterns, and each pixel's n samples cover the square evenly (less noise than
// independent samples at the same count).
inline vec2 bounce_sample(const vec2& rotation, int k, int n) {
    constexpr float golden = 0.618033988749894848f;
    const float u = (static_cast<float>(k) + 0.5f) / static_cast<float>(n) + rotation.x;
    const float v = static_cast<float>(k) * golden + rotation.y;
    return {u - std::floor(u), v - std::floor(v)};
}

// A direction about the unit normal n with density cos(θ)/π.
inline vec3 cosine_direction(const vec3& n, float u1, float u2) {
    const float r = std::sqrt(u1);
    const float phi = 2.0f * kPi * u2;
    vec3 t, b;
    orthonormal_basis(n, t, b);
    const float z = std::sqrt(std::max(0.0f, 1.0f - u1));
    return t * (r * std::cos(phi)) + b * (r * std::sin(phi)) + n * z;
}

}  // namespace celbound
