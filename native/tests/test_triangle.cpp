// Watertight ray/triangle intersection: no gaps at shared edges and vertices, correct barycentrics,
// the (t_min, t_max) range, two-sided hits.
#include "geometry/triangle.hpp"

#include "test_support.hpp"

#include <gtest/gtest.h>

#include <array>
#include <random>
#include <vector>

namespace celbound {
namespace {

using test::random_in_box;
using test::random_unit;

bool hit_once(const vec3& o, const vec3& d, const vec3& v0, const vec3& v1, const vec3& v2, TriangleHit& h,
              float t_min = 0.0f, float t_max = kInfinity) {
    return intersect_triangle(make_watertight_ray(o, d), v0, v1, v2, t_min, t_max, h);
}

// A direction within `max_angle` of the unit axis `axis`.
vec3 direction_near(std::mt19937& rng, const vec3& axis, float max_angle) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const float cos_max = std::cos(max_angle);
    const float z = cos_max + (1.0f - cos_max) * u(rng);
    const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
    const float phi = 2.0f * kPi * u(rng);
    vec3 t, b;
    orthonormal_basis(axis, t, b);
    return glm::normalize(t * (r * std::cos(phi)) + b * (r * std::sin(phi)) + axis * z);
}

struct Soup {
    std::vector<std::array<vec3, 3>> triangles;
};

Soup soup_of(const MeshData& d) {
    Soup s;
    for (const uvec3& t : d.triangles) s.triangles.push_back({d.positions[t.x], d.positions[t.y], d.positions[t.z]});
    return s;
}

// Whether every triangle faces the direction the same way: the surface, seen along d, is a single layer
// without folds, so a ray through its interior must meet it.
bool single_layer(const Soup& s, const vec3& d) {
    int pos = 0, neg = 0;
    for (const auto& t : s.triangles) {
        const float c = glm::dot(glm::cross(t[1] - t[0], t[2] - t[0]), d);
        if (c > 0.0f) ++pos;
        else if (c < 0.0f) ++neg;
        else return false;
    }
    return pos == 0 || neg == 0;
}

int count_hits(const Soup& s, const vec3& o, const vec3& d) {
    const WatertightRay r = make_watertight_ray(o, d);
    int hits = 0;
    for (const auto& t : s.triangles) {
        TriangleHit h;
        if (intersect_triangle(r, t[0], t[1], t[2], 0.0f, kInfinity, h)) ++hits;
    }
    return hits;
}

// A closed fan of `n` triangles about a centre vertex, its rim slightly out of plane.
Soup fan(std::mt19937& rng, const vec3& centre, int n, float radius, float rim_jitter) {
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::vector<vec3> rim;
    for (int k = 0; k < n; ++k) {
        const float phi = 2.0f * kPi * (static_cast<float>(k) + 0.3f * u(rng)) / static_cast<float>(n);
        rim.push_back(centre + vec3(radius * std::cos(phi), radius * std::sin(phi), rim_jitter * u(rng)));
    }
    Soup s;
    for (int k = 0; k < n; ++k) s.triangles.push_back({centre, rim[k], rim[(k + 1) % n]});
    return s;
}

TEST(Watertight, RaysThroughAFanCentreVertexNeverSlipThrough) {
    std::mt19937 rng(31);
    int tested = 0;
    for (int f = 0; f < 40; ++f) {
        const vec3 centre = random_in_box(rng, vec3(-50.0f), vec3(50.0f));
        const Soup s = fan(rng, centre, 5 + f % 11, 0.5f + 0.1f * static_cast<float>(f % 7), 0.05f);
        for (int r = 0; r < 500; ++r) {
            const vec3 up = r % 2 ? vec3(0, 0, 1) : vec3(0, 0, -1);  // from above (front) and below (back)
            const vec3 d = direction_near(rng, -up, 1.0f);
            if (!single_layer(s, d)) continue;
            ++tested;
            // Aim exactly at the shared vertex, and at points of the shared spokes.
            const vec3 target = r % 3 == 0 ? centre
                                           : glm::mix(centre, s.triangles[r % s.triangles.size()][1],
                                                      std::uniform_real_distribution<float>(0.0f, 1.0f)(rng));
            const float dist = 1.0f + 10.0f * std::uniform_real_distribution<float>(0.0f, 1.0f)(rng);
            const vec3 o = target - d * dist;
            ASSERT_GE(count_hits(s, o, d), 1) << "ray slipped through fan " << f << " ray " << r;
        }
    }
    EXPECT_GT(tested, 10000);
}

TEST(Watertight, AxisAlignedRaysThroughGridVerticesAndEdges) {
    // Rays along an axis through exact vertex and edge-midpoint positions: edge functions are exactly 0.
    for (float x0 : {0.0f, -3.0f, 1000.0f}) {
        const MeshData g = test::grid(8, 0.125f, x0);
        const Soup s = soup_of(g);
        for (int j = 1; j < 16; ++j)
            for (int i = 1; i < 16; ++i) {
                const vec3 target(x0 + 0.0625f * static_cast<float>(i), x0 + 0.0625f * static_cast<float>(j), 0.0f);
                for (float side : {1.0f, -1.0f}) {
                    const vec3 d(0.0f, 0.0f, -side);
                    EXPECT_GE(count_hits(s, target - d * 3.0f, d), 1)
                        << "x0 " << x0 << " at (" << i << ", " << j << ") side " << side;
                }
            }
    }
}

TEST(Watertight, ObliqueRaysThroughAJitteredGridNeverSlipThrough) {
    std::mt19937 rng(47);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (float x0 : {-1.0f, 250.0f}) {
        const int n = 16;
        const float step = 0.125f;
        const MeshData g = test::grid(n, step, x0, 0.02f, 3);
        const Soup s = soup_of(g);
        const auto row = static_cast<std::uint32_t>(n + 1);
        int tested = 0;
        for (int r = 0; r < 6000; ++r) {
            const vec3 d = direction_near(rng, r % 2 ? vec3(0, 0, -1) : vec3(0, 0, 1), 0.9f);
            if (!single_layer(s, d)) continue;
            // An interior vertex, a point on an edge between interior-ish vertices, or an interior point.
            const auto i = 2 + static_cast<std::uint32_t>(u(rng) * (n - 4));
            const auto j = 2 + static_cast<std::uint32_t>(u(rng) * (n - 4));
            const vec3 a = g.positions[j * row + i];
            vec3 target = a;
            const int kind = r % 4;
            if (kind == 1) target = glm::mix(a, g.positions[j * row + i + 1], u(rng));
            if (kind == 2) target = glm::mix(a, g.positions[(j + 1) * row + i], u(rng));
            if (kind == 3) target = glm::mix(a, g.positions[(j + 1) * row + i + 1], u(rng));
            const vec3 o = target - d * (0.5f + 5.0f * u(rng));
            ++tested;
            ASSERT_GE(count_hits(s, o, d), 1) << "x0 " << x0 << " ray " << r;
        }
        EXPECT_GT(tested, 5000);
    }
}

TEST(Barycentrics, KnownPointsOnAnAxisAlignedTriangle) {
    const vec3 v0(0, 0, 0), v1(2, 0, 0), v2(0, 3, 0);
    const std::array<std::array<float, 2>, 6> cases{{{0.25f, 0.25f}, {0.5f, 0.0f}, {0.0f, 0.5f}, {0.1f, 0.8f},
                                                      {1.0f, 0.0f}, {0.0f, 0.0f}}};
    for (const auto& c : cases) {
        const vec3 p = v0 * (1 - c[0] - c[1]) + v1 * c[0] + v2 * c[1];
        TriangleHit h;
        ASSERT_TRUE(hit_once(p + vec3(0, 0, 5), vec3(0, 0, -1), v0, v1, v2, h)) << c[0] << ", " << c[1];
        EXPECT_FLOAT_EQ(h.t, 5.0f);
        EXPECT_NEAR(h.b1, c[0], 1e-6f);
        EXPECT_NEAR(h.b2, c[1], 1e-6f);
    }
    TriangleHit h;
    EXPECT_FALSE(hit_once(vec3(1.1f, 1.6f, 5), vec3(0, 0, -1), v0, v1, v2, h));  // beyond the hypotenuse
    EXPECT_FALSE(hit_once(vec3(-0.01f, 1.0f, 5), vec3(0, 0, -1), v0, v1, v2, h));
}

TEST(Barycentrics, RandomTrianglesAndObliqueRays) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    int checked = 0;
    for (int k = 0; k < 5000; ++k) {
        const vec3 v0 = random_in_box(rng, vec3(-3), vec3(3));
        const vec3 v1 = random_in_box(rng, vec3(-3), vec3(3));
        const vec3 v2 = random_in_box(rng, vec3(-3), vec3(3));
        const vec3 n = glm::cross(v1 - v0, v2 - v0);
        if (glm::length(n) < 0.5f) continue;
        float b1 = u(rng), b2 = u(rng);
        if (b1 + b2 > 1.0f) {
            b1 = 1 - b1;
            b2 = 1 - b2;
        }
        const vec3 p = v0 * (1 - b1 - b2) + v1 * b1 + v2 * b2;
        const vec3 d = random_unit(rng);
        if (std::abs(glm::dot(d, glm::normalize(n))) < 0.2f) continue;  // grazing: ill-conditioned
        const float dist = 0.5f + 4.0f * u(rng);
        TriangleHit h;
        const bool inside = std::min({b1, b2, 1 - b1 - b2}) > 1e-3f;
        const bool hit = hit_once(p - d * dist, d, v0, v1, v2, h);
        if (inside) {
            ASSERT_TRUE(hit) << k;
            EXPECT_NEAR(h.t, dist, 1e-4f) << k;
            EXPECT_NEAR(h.b1, b1, 1e-4f) << k;
            EXPECT_NEAR(h.b2, b2, 1e-4f) << k;
            const vec3 q = v0 * (1 - h.b1 - h.b2) + v1 * h.b1 + v2 * h.b2;
            EXPECT_LT(glm::length(q - p), 1e-4f) << k;
            ++checked;
        }
        // The same point pushed just outside an edge is missed.
        const vec3 outside = v0 * (1 + 0.05f) + v1 * b1 * 0.5f + v2 * -(0.05f + 0.5f * b1);
        TriangleHit h2;
        EXPECT_FALSE(hit_once(outside - d * dist, d, v0, v1, v2, h2)) << k;
    }
    EXPECT_GT(checked, 2000);
}

TEST(RayRange, TMinAndTMaxAreExclusive) {
    const vec3 v0(-1, -1, 0), v1(1, -1, 0), v2(0, 1, 0);
    const vec3 o(0, 0, 5), d(0, 0, -1);  // hit at t = 5
    TriangleHit h;
    EXPECT_TRUE(hit_once(o, d, v0, v1, v2, h, 0.0f, kInfinity));
    EXPECT_FLOAT_EQ(h.t, 5.0f);
    EXPECT_FALSE(hit_once(o, d, v0, v1, v2, h, 0.0f, 5.0f));
    EXPECT_TRUE(hit_once(o, d, v0, v1, v2, h, 0.0f, 5.001f));
    EXPECT_FALSE(hit_once(o, d, v0, v1, v2, h, 5.0f, kInfinity));
    EXPECT_TRUE(hit_once(o, d, v0, v1, v2, h, 4.999f, kInfinity));
    EXPECT_FALSE(hit_once(o, d, v0, v1, v2, h, 1.0f, 4.0f));
    // Behind the origin: no hit for t_min = 0, a negative t when the range allows it.
    EXPECT_FALSE(hit_once(o, -d, v0, v1, v2, h, 0.0f, kInfinity));
    ASSERT_TRUE(hit_once(o, -d, v0, v1, v2, h, -10.0f, kInfinity));
    EXPECT_FLOAT_EQ(h.t, -5.0f);
    // A miss leaves the hit record untouched.
    TriangleHit untouched{1.5f, 0.25f, 0.5f};
    EXPECT_FALSE(hit_once(o, d, v0, v1, v2, untouched, 0.0f, 2.0f));
    EXPECT_EQ(untouched.t, 1.5f);
    EXPECT_EQ(untouched.b1, 0.25f);
}

TEST(TwoSided, BackFacesAreHitWithTheSameBarycentrics) {
    const vec3 v0(-1, -1, 0), v1(1, -1, 0), v2(0, 1, 0);  // counter-clockwise seen from +Z: front is +Z
    std::mt19937 rng(8);
    for (int k = 0; k < 200; ++k) {
        const vec3 p(0.3f * std::sin(static_cast<float>(k)), -0.2f + 0.3f * std::cos(static_cast<float>(k)), 0.0f);
        const vec3 d = direction_near(rng, vec3(0, 0, -1), 1.2f);
        TriangleHit front, back;
        ASSERT_TRUE(hit_once(p - d * 2.0f, d, v0, v1, v2, front)) << k;
        ASSERT_TRUE(hit_once(p + d * 2.0f, -d, v0, v1, v2, back)) << k;
        EXPECT_NEAR(front.t, 2.0f, 1e-5f);
        EXPECT_NEAR(back.t, 2.0f, 1e-5f);
        EXPECT_NEAR(front.b1, back.b1, 1e-5f);
        EXPECT_NEAR(front.b2, back.b2, 1e-5f);
        // The other winding is hit the same way, with the roles of the vertices swapped.
        TriangleHit swapped;
        ASSERT_TRUE(hit_once(p - d * 2.0f, d, v0, v2, v1, swapped));
        EXPECT_NEAR(swapped.b1, front.b2, 1e-5f);
        EXPECT_NEAR(swapped.b2, front.b1, 1e-5f);
    }
}

TEST(EdgeCases, ParallelRaysAndDominantAxis) {
    const vec3 v0(-1, -1, 0), v1(1, -1, 0), v2(0, 1, 0);
    TriangleHit h;
    EXPECT_FALSE(hit_once(vec3(-5, 0, 0), vec3(1, 0, 0), v0, v1, v2, h));    // in the triangle's plane
    EXPECT_FALSE(hit_once(vec3(-5, 0, 0.1f), vec3(1, 0, 0), v0, v1, v2, h)); // parallel above it
    // The shear maps the ray's dominant axis to z.
    for (int axis = 0; axis < 3; ++axis)
        for (float sign : {1.0f, -1.0f}) {
            vec3 d(0.2f, -0.3f, 0.25f);
            d[axis] = sign;
            const WatertightRay r = make_watertight_ray(vec3(0.0f), d);
            EXPECT_EQ(r.kz, axis);
            EXPECT_FLOAT_EQ(r.sz, 1.0f / d[axis]);
        }
}

}  // namespace
}  // namespace celbound
