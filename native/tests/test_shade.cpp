// The lighting term at a surface point: ambient, direct light with hard shadows, one-bounce indirect light.
#include "shade/shade.hpp"

#include "base/thread_pool.hpp"
#include "indirect/irradiance_cache.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace celbound {
namespace {

SurfacePoint facing_up(const vec3& p, const vec3& normal = vec3(0, 0, 1)) {
    SurfacePoint s{};
    s.position = p;
    s.geometric_normal = glm::normalize(normal);
    s.shading_normal = glm::normalize(normal);
    return s;
}

Light sun_towards(const vec3& to_light, float strength) {
    Light l;
    l.type = LightType::Sun;
    l.energy = strength;
    l.direction = -to_light;
    return l;
}

TEST(Ambient, LuminanceTimesStrength) {
    World w;
    w.color = vec3(0.5f, 0.25f, 1.0f);
    w.strength = 2.0f;
    EXPECT_NEAR(ambient_lighting(w), 2.0f * (0.2126f * 0.5f + 0.7152f * 0.25f + 0.0722f), 1e-6f);
}

TEST(DirectLighting, SunOfStrengthPiGivesOneAtNormalIncidence) {
    Scene scene;
    scene.add_light(sun_towards(vec3(0, 0, 1), kPi));
    scene.prepare();
    ShadingCounters c;
    EXPECT_NEAR(direct_lighting(scene, facing_up(vec3(0.0f)), true, c), 1.0f, 1e-6f);
    EXPECT_EQ(c.shadow_rays, 1u);
    // n·l = cos 60° = 0.5.
    EXPECT_NEAR(direct_lighting(scene, facing_up(vec3(0.0f), vec3(std::sqrt(3.0f), 0, 1)), true, c), 0.5f, 1e-6f);
    // Facing away: nothing, and no shadow ray spent on it.
    ShadingCounters away;
    EXPECT_EQ(direct_lighting(scene, facing_up(vec3(0.0f), vec3(0, 0, -1)), true, away), 0.0f);
    EXPECT_EQ(away.shadow_rays, 0u);
    // Two lights add.
    scene.add_light(sun_towards(vec3(1, 0, 0), 2.0f * kPi));
    EXPECT_NEAR(direct_lighting(scene, facing_up(vec3(0.0f), vec3(1, 0, 1)), false, c),
                (1.0f + 2.0f) * std::sqrt(0.5f), 1e-5f);
}

TEST(DirectLighting, HardShadowsFromOccluders) {
    Scene scene;
    scene.add_instance(scene.add_mesh(test::quad(-1, -1, 1, 1, 2)), mat4(1.0f), 0, {});  // a roof above
    scene.add_light(sun_towards(vec3(0, 0, 1), kPi));
    Light point;
    point.type = LightType::Point;
    point.energy = 4.0f * kPi * kPi;  // E = π at distance 1, so the lighting term is 1
    point.position = vec3(0, 0, 1);   // under the roof
    scene.add_light(point);
    scene.prepare();
    ShadingCounters c;
    const SurfacePoint s = facing_up(vec3(0.0f));
    EXPECT_NEAR(direct_lighting(scene, s, false, c), 2.0f, 1e-5f);
    EXPECT_EQ(c.shadow_rays, 0u);
    EXPECT_NEAR(direct_lighting(scene, s, true, c), 1.0f, 1e-5f);  // the sun is blocked, the point light is not
    EXPECT_EQ(c.shadow_rays, 2u);
    // Outside the roof's shadow both lights count.
    EXPECT_NEAR(direct_lighting(scene, facing_up(vec3(3, 0, 0)), true, c), 1.0f + 1.0f / (10.0f * std::sqrt(10.0f)), 1e-5f);
}

TEST(DirectLighting, GeometryBeyondAPointLightDoesNotShadow) {
    Scene scene;
    scene.add_instance(scene.add_mesh(test::quad(-1, -1, 1, 1, 2)), mat4(1.0f), 0, {});
    Light point;
    point.type = LightType::Point;
    point.energy = 100.0f;
    point.position = vec3(0, 0, 1.999f);  // just below the roof
    scene.add_light(point);
    scene.prepare();
    ShadingCounters c;
    EXPECT_GT(direct_lighting(scene, facing_up(vec3(0.0f)), true, c), 0.0f);
}

TEST(OffsetOrigin, LeavesOnTheSideOfTheDirection) {
    const SurfacePoint s = facing_up(vec3(1000, 0, 0));
    const vec3 up = offset_origin(s, vec3(0, 0, 1));
    const vec3 down = offset_origin(s, vec3(0.3f, 0, -1));
    EXPECT_GT(up.z, 0.0f);
    EXPECT_LT(down.z, 0.0f);
    EXPECT_LT(glm::length(up - s.position), 1.0f);
    EXPECT_GT(glm::length(up - s.position), 1e-3f);  // grows with the position's magnitude
}

TEST(Albedo, LuminanceOfTheBaseColourClampedToOne) {
    Material m;
    m.base_color = vec3(0.5f, 0.5f, 0.5f);
    EXPECT_NEAR(albedo(m, vec2(0.0f)), 0.5f, 1e-6f);
    m.base_color = vec3(3.0f);
    EXPECT_EQ(albedo(m, vec2(0.0f)), 1.0f);
}

// Ten dim point lights, then a bright sun, all unblocked: once the sun's ray is known the point's interval
// (the dim lights still unknown) lies in the top band, so the branch and bound, which casts the largest
// term's ray first, stops after one ray (in light order it would cast ten more first), and the packet
// pass's first ray (first_shadow_light) is the sun's. The band is the full evaluation's.
TEST(BranchAndBound, CastsTheLargestTermsRayFirst) {
    Scene scene;
    scene.add_instance(scene.add_mesh(test::quad(-20, -20, 20, 20, 0)), mat4(1.0f), 0, {});
    for (int i = 0; i < 10; ++i) {
        Light dim;
        dim.type = LightType::Point;
        dim.energy = 1.0f;  // about 0.001 of lighting each at 5 m
        dim.position = vec3(4.0f * std::cos(0.6f * static_cast<float>(i)), 4.0f * std::sin(0.6f * static_cast<float>(i)), 3.0f);
        scene.add_light(dim);
    }
    scene.add_light(sun_towards(vec3(0, 0, 1), kPi));  // 1 at the point
    scene.prepare();
    LightingContext context;
    context.scene = &scene;
    context.options.bounces = 0;
    const std::vector<float> thresholds{0.5f};
    BandRule rule;
    rule.thresholds = &thresholds;
    const SurfacePoint s = facing_up(vec3(0.0f, 0.0f, 0.0f));
    ShadingScratch scratch;
    KnownVisibility known;
    EXPECT_EQ(first_shadow_light(context, s, rule, true, scratch, known), 10u);
    EXPECT_EQ(first_shadow_light(context, s, rule, false, scratch, known), 0u);  // the full evaluation: in order
    ShadingCounters bounded, full;
    const PointShading b = shade_point(context, s, rule, 0, 0, true, scratch, bounded);
    EXPECT_EQ(bounded.shadow_rays, 1u);
    EXPECT_EQ(bounded.shadow_rays_skipped, 10u);
    const PointShading f = shade_point(context, s, rule, 0, 0, false, scratch, full);
    EXPECT_EQ(full.shadow_rays, 11u);
    EXPECT_EQ(b.band, 1);
    EXPECT_EQ(b.band, f.band);
    EXPECT_EQ(b.value, f.value);
}

// The prune pass's bounds on the cached indirect term (KnownVisibility::indirect_lo, indirect_hi): where
// they decide the band with the point's light terms, the branch and bound looks nothing up; where they do
// not, it looks the cache up. Either way the band and value are the full evaluation's.
TEST(BranchAndBound, IndirectBoundsSpareTheCacheLookUpWhereTheyDecide) {
    Scene scene;
    scene.add_instance(scene.add_mesh(test::quad(-4, -4, 4, 4, 0)), mat4(1.0f), 0, {});
    scene.add_instance(scene.add_mesh(test::quad(-1, -1, 1, 1, 1)), mat4(1.0f), 1, {});
    scene.add_light(sun_towards(vec3(0, 0, 1), kPi));
    scene.prepare();
    ThreadPool pool(1);
    IrradianceCache cache;
    cache.prepare(scene, IrradianceCacheOptions{false, 8, 32}, pool, {});
    ASSERT_FALSE(cache.empty());
    LightingContext context;
    context.scene = &scene;
    context.options.shadows = false;  // every light term known: only the indirect term can leave it open
    context.cache = &cache;
    // Under the small quad, facing the lit ground: no direct light, some indirect.
    const SurfacePoint s = facing_up(vec3(0.5f, 0.5f, 0.9f), vec3(0, 0, -1));
    const float v = cached_indirect(context, s);
    ASSERT_GT(v, 0.0f);
    const std::vector<float> thresholds{2.0f * v + 0.1f};  // the point's lighting lies well inside band 0
    BandRule rule;
    rule.thresholds = &thresholds;
    ShadingScratch scratch;
    ShadingCounters unused;
    const PointShading full = shade_point(context, s, rule, 0, 0, false, scratch, unused);
    auto bounded = [&](float lo, float hi, std::uint64_t saved) {
        KnownVisibility known;
        known.indirect_lo = lo;
        known.indirect_hi = hi;
        ShadingCounters counters;
        const PointShading b = shade_point(context, s, rule, 0, 0, true, scratch, counters, known);
        EXPECT_EQ(counters.indirect_lookups_saved, saved) << "[" << lo << ", " << hi << "]";
        EXPECT_EQ(b.band, full.band);
        EXPECT_EQ(b.value, full.value);
        KnownVisibility first = known;  // the packet pass's test agrees: no ray either way
        EXPECT_EQ(first_shadow_light(context, s, rule, true, scratch, first), kInvalidIndex);
    };
    bounded(v, v, 1);
    bounded(0.0f, 1e30f, 0);
}

}  // namespace
}  // namespace celbound
