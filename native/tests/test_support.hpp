// Shared helpers of the C++ tests: procedural meshes, random points and small scenes.
#pragma once

#include "celbound/geometry.hpp"
#include "celbound/mesh.hpp"

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace celbound::test {

inline vec3 random_in_box(std::mt19937& rng, const vec3& lo, const vec3& hi) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    return lo + (hi - lo) * vec3(u(rng), u(rng), u(rng));
}

inline vec3 random_unit(std::mt19937& rng) {
    std::normal_distribution<float> n(0.0f, 1.0f);
    for (;;) {
        const vec3 v(n(rng), n(rng), n(rng));
        const float len = glm::length(v);
        if (len > 1e-3f) return v / len;
    }
}

// `count` random triangles with vertices within `size` of a centre drawn from [lo, hi]^3.
inline MeshData random_soup(std::mt19937& rng, std::size_t count, float lo, float hi, float size) {
    MeshData d;
    for (std::size_t i = 0; i < count; ++i) {
        const vec3 c = random_in_box(rng, vec3(lo), vec3(hi));
        const auto base = static_cast<std::uint32_t>(d.positions.size());
        for (int k = 0; k < 3; ++k) d.positions.push_back(c + random_in_box(rng, vec3(-size), vec3(size)));
        d.triangles.push_back(uvec3(base, base + 1, base + 2));
    }
    return d;
}

// An n x n grid of quads (2 n^2 triangles, shared vertices) over [x0, x0 + n*step]^2 in the plane z = 0,
// optionally with the interior vertices jittered (in x, y and z) by up to `jitter`.
inline MeshData grid(int n, float step, float x0 = 0.0f, float jitter = 0.0f, std::uint32_t seed = 1) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    MeshData d;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            vec3 p(x0 + step * static_cast<float>(i), x0 + step * static_cast<float>(j), 0.0f);
            if (jitter > 0.0f && i > 0 && j > 0 && i < n && j < n) p += jitter * vec3(u(rng), u(rng), u(rng));
            d.positions.push_back(p);
        }
    const auto row = static_cast<std::uint32_t>(n + 1);
    for (std::uint32_t j = 0; j < static_cast<std::uint32_t>(n); ++j)
        for (std::uint32_t i = 0; i < static_cast<std::uint32_t>(n); ++i) {
            const std::uint32_t a = j * row + i, b = a + 1, c = a + row, e = c + 1;
            // Alternate the diagonal so that vertices with 4, 6 and 8 incident triangles all occur.
            if ((i + j) % 2 == 0) {
                d.triangles.push_back(uvec3(a, b, e));
                d.triangles.push_back(uvec3(a, e, c));
            } else {
                d.triangles.push_back(uvec3(a, b, c));
                d.triangles.push_back(uvec3(b, e, c));
            }
        }
    return d;
}

// A closed UV sphere (shared vertices, smooth normals).
inline MeshData uv_sphere(float radius, int segments, int rings) {
    MeshData d;
    d.positions.push_back(vec3(0, 0, radius));
    for (int r = 1; r < rings; ++r) {
        const float theta = kPi * static_cast<float>(r) / static_cast<float>(rings);
        for (int s = 0; s < segments; ++s) {
            const float phi = 2.0f * kPi * static_cast<float>(s) / static_cast<float>(segments);
            d.positions.push_back(radius * vec3(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                                std::cos(theta)));
        }
    }
    d.positions.push_back(vec3(0, 0, -radius));
    const auto seg = static_cast<std::uint32_t>(segments);
    const auto bottom = static_cast<std::uint32_t>(d.positions.size() - 1);
    for (std::uint32_t s = 0; s < seg; ++s) d.triangles.push_back(uvec3(0, 1 + s, 1 + (s + 1) % seg));
    for (std::uint32_t r = 0; r + 2 < static_cast<std::uint32_t>(rings); ++r)
        for (std::uint32_t s = 0; s < seg; ++s) {
            const std::uint32_t a = 1 + r * seg + s, b = 1 + r * seg + (s + 1) % seg;
            d.triangles.push_back(uvec3(a, a + seg, b));
            d.triangles.push_back(uvec3(b, a + seg, b + seg));
        }
    const std::uint32_t last = 1 + (static_cast<std::uint32_t>(rings) - 2) * seg;
    for (std::uint32_t s = 0; s < seg; ++s) d.triangles.push_back(uvec3(last + s, bottom, last + (s + 1) % seg));
    for (const vec3& p : d.positions) d.normals.push_back(glm::normalize(p));
    return d;
}

// A two-triangle quad in the plane z = `z` spanning [x0, x1] x [y0, y1], facing +Z.
inline MeshData quad(float x0, float y0, float x1, float y1, float z) {
    MeshData d;
    d.positions = {vec3(x0, y0, z), vec3(x1, y0, z), vec3(x1, y1, z), vec3(x0, y1, z)};
    d.triangles = {uvec3(0, 1, 2), uvec3(0, 2, 3)};
    return d;
}

// Whether ensure_built() keeps a triangle (the same test as mesh.cpp: non-zero, finite cross product).
inline bool kept_by_mesh(const MeshData& d, std::uint32_t tri) {
    const uvec3 t = d.triangles[tri];
    const vec3 n = glm::cross(d.positions[t.y] - d.positions[t.x], d.positions[t.z] - d.positions[t.x]);
    return glm::dot(n, n) > 0.0f && all_finite(n);
}

inline mat4 translate(const vec3& t) { return glm::translate(mat4(1.0f), t); }
inline mat4 rotate(float radians, const vec3& axis) { return glm::rotate(mat4(1.0f), radians, axis); }
inline mat4 scale(const vec3& s) { return glm::scale(mat4(1.0f), s); }

// A camera-to-world matrix looking from `eye` at `target` (the camera's −Z axis), `up` roughly +Y.
inline mat4 look_at(const vec3& eye, const vec3& target, const vec3& up = vec3(0, 0, 1)) {
    const vec3 f = glm::normalize(target - eye);
    const vec3 r = glm::normalize(glm::cross(f, up));
    mat4 m(1.0f);
    m[0] = vec4(r, 0.0f);
    m[1] = vec4(glm::cross(r, f), 0.0f);
    m[2] = vec4(-f, 0.0f);
    m[3] = vec4(eye, 1.0f);
    return m;
}

}  // namespace celbound::test
