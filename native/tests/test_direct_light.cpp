// Direct light at a point (lighting/direct_light.hpp): sampled_direct_lighting is direct_lighting bit for bit
// while the shadow-ray budget covers every light that needs a ray, an unbiased estimate of it beyond, casts
// at most its budget of rays, and samples every light whose share is at least one ray's weight every time.
#include "celbound/scene.hpp"
#include "lighting/direct_light.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

namespace celbound {
namespace {

// A grey ground quad, a floating random soup over it (the occluders) and `lights` point lights of random
// power around, plus a sun; `p` a point on the ground under the soup.
void many_lights(Scene& scene, int lights, std::uint32_t seed) {
    std::mt19937 rng(seed);
    Material grey;
    grey.base_color = vec3(0.8f);
    scene.add_material(grey);
    scene.add_instance(scene.add_mesh(test::quad(-8, -8, 8, 8, 0)), mat4(1.0f), 0, {});
    scene.add_instance(scene.add_mesh(test::random_soup(rng, 80, -2.0f, 2.0f, 0.8f)), test::translate(vec3(0, 0, 1.5f)), 1, {});
    std::uniform_real_distribution<float> xy(-6.0f, 6.0f), power(20.0f, 400.0f);
    for (int i = 0; i < lights; ++i) {
        Light point;
        point.type = LightType::Point;
        point.position = vec3(xy(rng), xy(rng), 3.0f);
        point.energy = power(rng);
        scene.add_light(point);
    }
    Light sun;
    sun.type = LightType::Sun;
    sun.direction = glm::normalize(vec3(0.3f, 0.2f, -1.0f));
    sun.energy = 2.0f;
    scene.add_light(sun);
    scene.prepare();
}

SurfacePoint ground_point(float x, float y) {
    SurfacePoint s{};
    s.position = vec3(x, y, 0.0f);
    s.geometric_normal = s.shading_normal = vec3(0, 0, 1);
    return s;
}

std::uint32_t bits(float v) {
    std::uint32_t b;
    std::memcpy(&b, &v, sizeof b);
    return b;
}

TEST(SampledDirectLighting, SameBitsAsDirectLightingWhileTheBudgetCoversEveryRay) {
    Scene scene;
    many_lights(scene, 5, 3);  // six lights in all, each needing a ray where it faces the point
    std::vector<LightTerm> terms;
    for (int k = 0; k < 40; ++k) {
        const SurfacePoint s = ground_point(-3.0f + 0.15f * static_cast<float>(k), 0.7f - 0.05f * static_cast<float>(k));
        ShadingCounters exact, sampled;
        const float want = direct_lighting(scene, s, true, exact);
        ASSERT_LE(exact.shadow_rays, 6u);
        for (const float u : {0.0f, 0.5f, 0.999f}) {
            ShadingCounters c;
            EXPECT_EQ(bits(sampled_direct_lighting(scene, s, true, 6, u, terms, c)), bits(want)) << k;
            EXPECT_EQ(c.shadow_rays, exact.shadow_rays);
        }
        ShadingCounters off;  // without shadows no light needs a ray: any budget is the exact sum
        EXPECT_EQ(bits(sampled_direct_lighting(scene, s, false, 1, 0.3f, terms, off)), bits(direct_lighting(scene, s, false, off)));
        EXPECT_EQ(off.shadow_rays, 0u);
    }
}

TEST(SampledDirectLighting, UnbiasedWithinItsBudgetOfRays) {
    Scene scene;
    many_lights(scene, 40, 7);
    std::vector<LightTerm> terms;
    int mixed = 0;  // points where some rays are blocked and some are not: the estimate must vary there
    for (int k = 0; k < 12; ++k) {
        const SurfacePoint s = ground_point(-2.4f + 0.4f * static_cast<float>(k), 0.3f * static_cast<float>(k % 5) - 0.6f);
        ShadingCounters exact;
        const double want = direct_lighting(scene, s, true, exact);
        ASSERT_GT(exact.shadow_rays, 4u);
        // The mean over u stratified across [0, 1) is the exact sum up to the strata's width.
        const int strata = 4096;
        double mean = 0.0, lo = 1e30, hi = 0.0;
        for (int j = 0; j < strata; ++j) {
            ShadingCounters c;
            const double v = sampled_direct_lighting(scene, s, true, 4, (static_cast<float>(j) + 0.5f) / strata, terms, c);
            ASSERT_LE(c.shadow_rays, 4u);
            mean += v / strata;
            lo = std::min(lo, v);
            hi = std::max(hi, v);
        }
        EXPECT_NEAR(mean, want, 2e-3 * want) << k;
        if (hi - lo > 1e-3 * want) ++mixed;
    }
    EXPECT_GT(mixed, 0);  // the soup shadows some lights at some points
}

TEST(SampledDirectLighting, ALightWorthARayIsSampledEveryTime) {
    // A point under a roof: twenty dim lights above the roof (each needs a ray, every ray blocked) and one
    // bright light low at the side that the roof does not hide. The bright light holds more than half of
    // the lights' total, so with two rays every u samples it: the estimate is never 0.
    Scene scene;
    Material grey;
    grey.base_color = vec3(0.8f);
    scene.add_material(grey);
    scene.add_instance(scene.add_mesh(test::quad(-8, -8, 8, 8, 0)), mat4(1.0f), 0, {});
    scene.add_instance(scene.add_mesh(test::quad(-2, -2, 2, 2, 1)), mat4(1.0f), 1, {});
    for (int i = 0; i < 20; ++i) {
        Light dim;
        dim.type = LightType::Point;
        dim.position = vec3(-1.0f + 0.1f * static_cast<float>(i), 0.05f * static_cast<float>(i % 7), 3.0f);
        dim.energy = 10.0f;
        scene.add_light(dim);
    }
    Light bright;
    bright.type = LightType::Point;
    bright.position = vec3(8.0f, 0.0f, 0.5f);
    bright.energy = 40000.0f;
    scene.add_light(bright);
    scene.prepare();
    const SurfacePoint s = ground_point(0.0f, 0.0f);
    ShadingCounters exact;
    const double want = direct_lighting(scene, s, true, exact);
    ASSERT_EQ(exact.shadow_rays, 21u);
    ASSERT_NEAR(want, light_term(bright, s).value / kPi, 1e-6 * want);  // only the bright light gets through
    std::vector<LightTerm> terms;
    double mean = 0.0;
    for (int j = 0; j < 256; ++j) {
        ShadingCounters c;
        const double v = sampled_direct_lighting(scene, s, true, 2, (static_cast<float>(j) + 0.5f) / 256.0f, terms, c);
        EXPECT_GT(v, 0.0) << j;
        EXPECT_LE(c.shadow_rays, 2u);
        mean += v / 256.0;
    }
    EXPECT_NEAR(mean, want, 1e-2 * want);
}

}  // namespace
}  // namespace celbound
