// The irradiance cache (indirect/irradiance_cache.hpp): its bounds hold for every sampled point and normal,
// it is continuous, deterministic across thread counts, and close to the path estimator's reference where
// probes lie inside geometry, behind thin walls and in scenes much larger than their figures.
#include "celbound/errors.hpp"
#include "celbound/scene.hpp"
#include "geometry/sampling.hpp"
#include "indirect/irradiance_cache.hpp"
#include "shade/shade.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

namespace celbound {
namespace {

MeshData cube_mesh(const vec3& lo, const vec3& hi) {
    MeshData d;
    for (int i = 0; i < 8; ++i) d.positions.push_back(vec3(i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z));
    // Outward-facing (counter-clockwise seen from outside).
    const std::uint32_t f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                                    {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    for (const auto& t : f) d.triangles.push_back(uvec3(t[0], t[1], t[2]));
    return d;
}

void add_sun(Scene& scene, const vec3& direction, float energy = 3.0f) {
    Light sun;
    sun.type = LightType::Sun;
    sun.direction = glm::normalize(direction);
    sun.energy = energy;
    scene.add_light(sun);
}

SurfacePoint point_at(const vec3& p, const vec3& n) {
    SurfacePoint s{};
    s.position = p;
    s.geometric_normal = n;
    s.shading_normal = n;
    s.material = 0;
    return s;
}

// The path estimator's expectation at a point: the mean of albedo × direct light at the hits of many
// cosine-weighted rays (stratified), the quantity the cache's probes estimate.
double reference_indirect(const Scene& scene, const vec3& p, const vec3& n, int samples) {
    const SurfacePoint s = point_at(p, n);
    ShadingCounters counters;
    double sum = 0.0;
    for (int k = 0; k < samples; ++k) {
        const vec2 u = bounce_sample(vec2(0.37f, 0.71f), k, samples);
        const vec3 dir = cosine_direction(n, u.x, u.y);
        Ray ray;
        ray.origin = offset_origin(s, dir);
        ray.direction = dir;
        Hit hit;
        if (!scene.closest_hit(ray, hit)) continue;
        const SurfacePoint q = scene.surface_at(ray, hit);
        sum += static_cast<double>(albedo(scene.material(q.material), q.uv)) * direct_lighting(scene, q, true, counters);
    }
    return sum / samples;
}

// A white material (albedo 0.9) and a one-sided ground quad from −half to half in x and y at z = 0
// (instance 0); later instances take the material too (slot 0).
void white_ground(Scene& scene, float half) {
    Material white;
    white.base_color = vec3(0.9f);
    scene.add_material(white);
    scene.add_instance(scene.add_mesh(test::quad(-half, -half, half, half, 0)), mat4(1.0f), 0, {});
}

IrradianceCache built_cache(const Scene& scene, int resolution = 12, int rays = 128, int threads = 2) {
    ThreadPool pool(threads);
    IrradianceCache cache;
    cache.prepare(scene, IrradianceCacheOptions{true, resolution, rays}, pool, {});
    return cache;
}

void random_scene(Scene& scene, std::uint32_t seed) {
    std::mt19937 rng(seed);
    Material grey;
    grey.base_color = vec3(0.8f);
    scene.add_material(grey);
    scene.add_instance(scene.add_mesh(test::quad(-6, -6, 6, 6, 0)), mat4(1.0f), 0, {});
    scene.add_instance(scene.add_mesh(test::random_soup(rng, 60, -3.0f, 3.0f, 1.2f)), test::translate(vec3(0, 0, 2)), 1, {});
    scene.add_instance(scene.add_mesh(test::uv_sphere(0.8f, 16, 8)), test::translate(vec3(1.5f, -1, 1)), 2, {});
    add_sun(scene, test::random_unit(rng) - vec3(0, 0, 2));
    Light point;
    point.type = LightType::Point;
    point.position = vec3(-2, 2, 4);
    point.energy = 400.0f;
    scene.add_light(point);
    scene.prepare();
}

TEST(IrradianceCache, BoundsHoldForEverySampledPointAndNormal) {
    for (std::uint32_t seed = 1; seed <= 4; ++seed) {
        Scene scene;
        random_scene(scene, seed);
        const IrradianceCache cache = built_cache(scene, 8, 64);
        std::mt19937 rng(seed * 977u);
        std::uniform_real_distribution<float> unit(0.0f, 1.0f);
        int narrower = 0, small_boxes = 0;
        for (int b = 0; b < 150; ++b) {
            const vec3 c = test::random_in_box(rng, vec3(-7, -7, -1), vec3(7, 7, 6));
            const vec3 half = vec3(unit(rng), unit(rng), unit(rng)) * (b % 3 == 0 ? 3.0f : 0.4f);
            const Bounds3 box{c - half, c + half};
            NormalCone cone{test::random_unit(rng), unit(rng) * (b % 4 == 0 ? kPi : 0.8f)};
            const Interval iv = cache.bounds(box, cone);
            ASSERT_LE(iv.lo, iv.hi);
            for (int k = 0; k < 60; ++k) {
                const vec3 p = test::random_in_box(rng, box.lo, box.hi);
                // A normal in the cone: rotate the axis towards a random direction by up to the half-angle.
                vec3 n = cone.axis;
                const vec3 r = test::random_unit(rng);
                const vec3 side = glm::cross(cone.axis, r);
                if (glm::length(side) > 1e-3f) {
                    const float a = unit(rng) * std::min(cone.half_angle, kPi);
                    n = glm::normalize(std::cos(a) * cone.axis + std::sin(a) * glm::normalize(glm::cross(side, cone.axis)));
                }
                const float v = cache.evaluate(p, n);
                EXPECT_GE(static_cast<double>(v), iv.lo) << "seed " << seed << " box " << b;
                EXPECT_LE(static_cast<double>(v), iv.hi) << "seed " << seed << " box " << b;
            }
            double all_hi = 0.0;
            for (const ProbeGrid& g : cache.grids())
                for (const AmbientCube& p : g.probes)
                    for (float f : p.face) all_hi = std::max(all_hi, static_cast<double>(f));
            const bool small = b % 3 != 0 && b % 4 != 0;
            if (small) ++small_boxes;
            if (small && iv.hi - iv.lo < 0.5 * all_hi) ++narrower;
        }
        EXPECT_GT(3 * narrower, small_boxes) << "per-node bounds should be much tighter than the global range";
    }
}

// A box that reaches past 1e30 gets the bound over every probe and normal: a cube's odd part makes a value
// above its largest face where the light comes from between the axes (a lit card along (1, 1, 1) from the
// probes), up to (1 + √3)/2 of it.
TEST(IrradianceCache, BoundsBeyondRangeHoldBetweenTheAxes) {
    Scene scene;
    Material white;
    white.base_color = vec3(0.9f);
    scene.add_material(white);
    const vec3 d = glm::normalize(vec3(1.0f));
    // A card at 3d facing the origin (quad() faces +z: turn +z to −d), and a small cube at the origin.
    const vec3 axis = glm::cross(vec3(0, 0, 1), -d);
    const float angle = std::acos(glm::dot(vec3(0, 0, 1), -d));
    scene.add_instance(scene.add_mesh(test::quad(-1, -1, 1, 1, 0)),
                       test::translate(3.0f * d) * test::rotate(angle, glm::normalize(axis)), 0, {});
    scene.add_instance(scene.add_mesh(cube_mesh(vec3(-0.1f), vec3(0.1f))), mat4(1.0f), 0, {});
    add_sun(scene, d);  // travelling along d: it lights the card's face towards the origin
    scene.prepare();
    const IrradianceCache cache = built_cache(scene, 8, 128);
    double top = 0.0;
    for (const ProbeGrid& g : cache.grids())
        for (const AmbientCube& c : g.probes)
            for (const float f : c.face) top = std::max(top, static_cast<double>(f));
    const Interval iv = cache.bounds(Bounds3{vec3(-2e30f), vec3(2e30f)}, NormalCone{d, kPi});
    double best = 0.0;
    std::mt19937 rng(5);
    for (int k = 0; k < 4000; ++k) {
        const vec3 p = (0.2f + 2.6f * static_cast<float>(k % 40) / 40.0f) * d + 0.3f * test::random_unit(rng);
        const vec3 n = k % 40 == 0 ? d : glm::normalize(d + 0.3f * test::random_unit(rng));
        const double v = cache.evaluate(p, n);
        best = std::max(best, v);
        EXPECT_LE(v, iv.hi) << "normal " << n.x << " " << n.y << " " << n.z;
    }
    ASSERT_GT(best, 1.05 * top) << "the test needs a value above the largest face to mean anything";
}

TEST(IrradianceCache, ContinuousInPositionAndNormal) {
    Scene scene;
    random_scene(scene, 7);
    const IrradianceCache cache = built_cache(scene, 10, 64);
    float top = 0.0f;
    for (const ProbeGrid& g : cache.grids())
        for (const AmbientCube& p : g.probes)
            for (float f : p.face) top = std::max(top, f);
    ASSERT_GT(top, 0.0f);
    std::mt19937 rng(3);
    for (int line = 0; line < 20; ++line) {
        const vec3 a = test::random_in_box(rng, vec3(-6, -6, -0.5f), vec3(6, 6, 5));
        const vec3 b = test::random_in_box(rng, vec3(-6, -6, -0.5f), vec3(6, 6, 5));
        const vec3 n0 = test::random_unit(rng), n1 = test::random_unit(rng);
        // Steps of about a thousandth of a cell: a step (a voxel or triangle edge) would show as a jump.
        constexpr int steps = 20000;
        float prev = cache.evaluate(a, n0);
        for (int i = 1; i <= steps; ++i) {
            const float t = static_cast<float>(i) / steps;
            const vec3 n = glm::normalize(glm::mix(n0, n1, t) + vec3(1e-3f));
            const float v = cache.evaluate(glm::mix(a, b, t), n);
            ASSERT_LT(std::abs(v - prev), 0.01f * top) << "line " << line << " step " << i;
            prev = v;
        }
    }
}

TEST(IrradianceCache, SameBitsForAnyThreadCountAndReusedWhileContentStays) {
    Scene scene;
    random_scene(scene, 11);
    const IrradianceCache one = built_cache(scene, 8, 64, 1);
    const IrradianceCache three = built_cache(scene, 8, 64, 3);
    ASSERT_EQ(one.grids().size(), three.grids().size());
    for (std::size_t g = 0; g < one.grids().size(); ++g) {
        const auto& a = one.grids()[g].probes;
        const auto& b = three.grids()[g].probes;
        ASSERT_EQ(a.size(), b.size());
        EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(AmbientCube)), 0);
    }
    ThreadPool pool(2);
    IrradianceCache cache;
    const IrradianceCacheOptions o{true, 8, 64};
    EXPECT_FALSE(cache.prepare(scene, o, pool, {}).reused);
    const auto version = cache.version();
    scene.set_camera(Camera{});  // the camera is not content
    EXPECT_TRUE(cache.prepare(scene, o, pool, {}).reused);
    EXPECT_EQ(cache.version(), version);
    add_sun(scene, vec3(1, 0, -1));
    EXPECT_FALSE(cache.prepare(scene, o, pool, {}).reused);
    EXPECT_NE(cache.version(), version);
}

// Thirty point lights over the random scene: the probes' bounce hits sample four of the lights that need a
// shadow ray there (sampled_direct_lighting) instead of casting a ray to each. The cache then costs a
// fraction of the rays, stays deterministic across thread counts, and gives the surfaces about the indirect
// light of the cache that casts every ray (an unbiased estimate, averaged over the probes' rays and the
// filter's neighbours).
TEST(IrradianceCache, ManyLightsSampledAtBounceHitsCostFewRaysAndStayClose) {
    Scene scene;
    random_scene(scene, 13);
    std::mt19937 rng(13);
    std::uniform_real_distribution<float> xy(-5.0f, 5.0f), power(50.0f, 300.0f);
    for (int i = 0; i < 30; ++i) {
        Light point;
        point.type = LightType::Point;
        point.position = vec3(xy(rng), xy(rng), 4.5f);
        point.energy = power(rng);
        scene.add_light(point);
    }
    scene.prepare();
    auto build = [&](int light_samples, int threads) {
        ThreadPool pool(threads);
        IrradianceCache cache;
        IrradianceCacheOptions o{true, 8, 64};
        o.light_samples = light_samples;
        cache.prepare(scene, o, pool, {});
        return cache;
    };
    const IrradianceCache every = build(1000, 2), sampled = build(4, 2), sampled_one_thread = build(4, 1);
    EXPECT_LT(3 * sampled.stats().rays, every.stats().rays);
    for (std::size_t g = 0; g < sampled.grids().size(); ++g) {
        const auto& a = sampled.grids()[g].probes;
        const auto& b = sampled_one_thread.grids()[g].probes;
        EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(AmbientCube)), 0);
    }
    // Over points on the ground and on the sphere (normals up and out), the mean relative difference.
    double diff = 0.0, total = 0.0;
    for (int k = 0; k < 400; ++k) {
        const float t = static_cast<float>(k) / 400.0f;
        const bool ground = k % 2 == 0;
        const vec3 n = ground ? vec3(0, 0, 1) : glm::normalize(vec3(std::cos(40.0f * t), std::sin(40.0f * t), 0.3f));
        const vec3 p = ground ? vec3(-5.0f + 10.0f * t, 4.0f * std::sin(9.0f * t), 0.0f) : vec3(1.5f, -1.0f, 1.0f) + 0.8f * n;
        const double want = every.evaluate(p, n), got = sampled.evaluate(p, n);
        diff += std::abs(got - want);
        total += want;
    }
    ASSERT_GT(total, 0.0);
    EXPECT_LT(diff / total, 0.03);  // 1.1% when written: an unbiased estimate, averaged
}

TEST(IrradianceCache, CancelLeavesNoCache) {
    Scene scene;
    random_scene(scene, 5);
    ThreadPool pool(2);
    IrradianceCache cache;
    EXPECT_THROW(cache.prepare(scene, IrradianceCacheOptions{}, pool, [](double) { return false; }), Cancelled);
    EXPECT_TRUE(cache.empty());
    EXPECT_FALSE(cache.prepare(scene, IrradianceCacheOptions{true, 4, 16}, pool, {}).reused);
    EXPECT_FALSE(cache.empty());
}

// Above a wide lit ground, irradiance falls as (1 + cos θ)/2 with the normal's angle θ from straight down:
// linear in the normal, which is what the cube's odd part is. (The classic ambient cube, Σ n_i²·face(sign
// n_i), gives (1 + cos² θ)/2 there: 17% dark at 60° and 50% bright at 120°.)
TEST(IrradianceCache, OddPartLinearInTheNormalAboveALitGround) {
    Scene scene;
    white_ground(scene, 10.0f);
    scene.add_instance(scene.add_mesh(cube_mesh(vec3(8, 8, 0), vec3(9, 9, 4))), mat4(1.0f), 1, {});  // height
    add_sun(scene, vec3(0.2f, 0.1f, -1.0f));
    scene.prepare();
    const IrradianceCache cache = built_cache(scene, 12, 256);
    const vec3 p(-1.0f, 0.5f, 2.0f);
    for (const float degrees : {0.0f, 30.0f, 60.0f, 90.0f, 120.0f, 150.0f}) {
        const float a = degrees * kPi / 180.0f;
        const vec3 n(std::sin(a), 0.0f, -std::cos(a));
        const double ref = reference_indirect(scene, p, n, 4096);
        // 6% of the reference (the ground's edge, 79° from straight down, and the grid's interpolation),
        // plus 1% of the ground's brightest value.
        EXPECT_NEAR(cache.evaluate(p, n), ref, 0.06 * ref + 0.01) << degrees << " degrees from straight down";
    }
}

// A cube resting on a ground plane under a sun: probes inside the cube and under the one-sided ground see
// back faces and are filled from their neighbours, so the ground at the cube's foot and the cube's sides get
// about the reference's indirect light, neither darkened by the probes inside nor lit by them.
TEST(IrradianceCache, ProbesInsideGeometryNeitherDarkenNorLight) {
    Scene scene;
    white_ground(scene, 5.0f);
    scene.add_instance(scene.add_mesh(cube_mesh(vec3(-1, -1, 0), vec3(1, 1, 2))), mat4(1.0f), 1, {});
    add_sun(scene, vec3(0.4f, 0.3f, -1.0f));
    scene.prepare();
    const IrradianceCache cache = built_cache(scene, 12, 256);
    EXPECT_GT(cache.stats().probes_invalid, 0u);
    struct Probe {
        vec3 p, n;
    };
    const Probe points[] = {{{1.3f, 0.0f, 0.001f}, {0, 0, 1}},  {{-1.3f, 0.2f, 0.001f}, {0, 0, 1}},
                            {{0.3f, -1.4f, 0.001f}, {0, 0, 1}}, {{1.001f, 0.0f, 0.5f}, {1, 0, 0}},
                            {{-1.001f, 0.3f, 0.3f}, {-1, 0, 0}}, {{0.0f, -1.001f, 1.0f}, {0, -1, 0}}};
    for (const Probe& q : points) {
        const double ref = reference_indirect(scene, q.p, q.n, 4096);
        const double got = cache.evaluate(q.p, q.n);
        // A 12-probe grid resolves the contact shadow only to about a cell: 35% of the reference, plus an
        // absolute slack of 2% of the sun's lighting term (3/π).
        EXPECT_NEAR(got, ref, 0.35 * ref + 0.02) << "at " << q.p.x << "," << q.p.y << "," << q.p.z;
    }
}

// A thin wall (two one-sided quads back to back) with the sun on one side: the shadowed side's ground next
// to the wall must not pick up the lit side's bounce (light leaking through the wall).
TEST(IrradianceCache, NoLeakThroughThinWalls) {
    Scene scene;
    white_ground(scene, 5.0f);
    // The wall: the plane x = 0, 3 high, both faces (quad() faces +z; rotate it up).
    const auto wall = scene.add_mesh(test::quad(-5, 0, 5, 3, 0));
    const mat4 up = test::rotate(0.5f * kPi, vec3(1, 0, 0));  // y -> z: the quad now stands in the plane y = 0
    scene.add_instance(wall, up, 1, {});
    scene.add_instance(wall, test::rotate(kPi, vec3(0, 0, 1)) * up, 2, {});
    add_sun(scene, vec3(0.0f, 1.0f, -0.6f));  // shines towards +y: the −y side is lit, the +y side in shadow
    scene.prepare();
    const IrradianceCache cache = built_cache(scene, 12, 256);
    for (float y : {0.05f, 0.3f, 0.8f}) {
        const vec3 p(0.4f, y, 0.001f);
        const double dark = reference_indirect(scene, p, vec3(0, 0, 1), 4096);
        const double lit = reference_indirect(scene, vec3(p.x, -y, p.z), vec3(0, 0, 1), 4096);
        ASSERT_GT(lit, dark + 0.05) << "the two sides must differ for this test to mean anything";
        const double got = cache.evaluate(p, vec3(0, 0, 1));
        // Closer to the shadowed side's reference than to the lit side's.
        EXPECT_LT(std::abs(got - dark), 0.5 * std::abs(lit - dark)) << "y " << y << ": " << got << " vs " << dark << " / " << lit;
    }
}

// A 1 km ground plane with small figures: the global grid's cells would be ~60 m; the automatic detail
// grid over the figures gives them indirect light near the reference.
TEST(IrradianceCache, DetailGridForSmallFiguresOnAHugeGround) {
    Scene scene;
    white_ground(scene, 500.0f);
    const auto box = scene.add_mesh(cube_mesh(vec3(-0.5f, -0.5f, 0), vec3(0.5f, 0.5f, 1.8f)));
    for (int i = 0; i < 3; ++i) scene.add_instance(box, test::translate(vec3(2.0f * i - 2.0f, 0, 0)), 1 + i, {});
    add_sun(scene, vec3(0.3f, 0.5f, -1.0f));
    scene.prepare();
    const auto grids = plan_grids(scene, 16);
    ASSERT_EQ(grids.size(), 2u);
    EXPECT_LT(grids[0].box.hi.x - grids[0].box.lo.x, 12.0f);  // figures over 5 m, half that around them
    const IrradianceCache cache = built_cache(scene, 16, 256);
    const vec3 p(-1.0f, -0.7f, 0.001f), n(0, 0, 1);  // between two figures, on their sunny side
    const double ref = reference_indirect(scene, p, n, 4096);
    EXPECT_NEAR(cache.evaluate(p, n), ref, 0.3 * ref + 0.02);
    const vec3 side(0.501f, 0.0f, 0.9f), side_n(1, 0, 0);  // a figure's side
    const double ref_side = reference_indirect(scene, side, side_n, 4096);
    EXPECT_NEAR(cache.evaluate(side, side_n), ref_side, 0.3 * ref_side + 0.02);
}

}  // namespace
}  // namespace celbound
