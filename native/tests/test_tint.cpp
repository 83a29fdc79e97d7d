// Coloured light: which tint rule a scene gets, and the lit tint at a point (tint.hpp).
#include "shade/tint.hpp"

#include <gtest/gtest.h>

namespace celbound {
namespace {

Light sun(const vec3& color, const vec3& direction, float energy = 3.0f) {
    Light l;
    l.type = LightType::Sun;
    l.color = color;
    l.energy = energy;
    l.direction = direction;
    return l;
}

SurfacePoint facing(const vec3& normal) {
    SurfacePoint s{};
    s.shading_normal = s.geometric_normal = normal;
    return s;
}

void expect_near(const vec3& a, const vec3& b, float tol = 1e-5f) {
    EXPECT_NEAR(a.x, b.x, tol);
    EXPECT_NEAR(a.y, b.y, tol);
    EXPECT_NEAR(a.z, b.z, tol);
}

TEST(LightTint, GreyLightsAndWorldTintNothingExactly) {
    Scene scene;
    scene.add_light(sun(vec3(0.7f), vec3(0, 0, -1)));
    scene.set_world(World{vec3(0.2f), 1.0f, false});
    const LightTint t = light_tint(scene);
    EXPECT_EQ(t.kind, LightTint::Kind::White);
    EXPECT_EQ(t.world, vec3(1.0f));
    EXPECT_EQ(lit_tint(t, scene, facing(vec3(0, 0, 1))), vec3(1.0f));
}

TEST(LightTint, OneColouredSunGivesItsChromaticityAndTheShadeTheWorlds) {
    Scene scene;
    const vec3 orange(1.0f, 0.5f, 0.1f), blue(0.1f, 0.2f, 0.6f);
    scene.add_light(sun(orange, vec3(0, 0, -1)));
    scene.set_world(World{blue, 0.0f, false});  // no ambient: the lit tint is the sun's alone
    LightTint t = light_tint(scene);
    EXPECT_EQ(t.kind, LightTint::Kind::Constant);
    expect_near(lit_tint(t, scene, facing(vec3(0, 0, 1))), orange / luminance(orange));
    EXPECT_NEAR(luminance(lit_tint(t, scene, facing(vec3(0, 0, 1)))), 1.0f, 1e-6f);

    scene.set_world(World{blue, 0.5f, false});
    t = light_tint(scene);
    EXPECT_EQ(t.kind, LightTint::Kind::PerPoint);
    expect_near(t.world, blue / luminance(blue));
    // Facing away from the sun: the ambient's colour alone.
    expect_near(lit_tint(t, scene, facing(vec3(0, 0, -1))), blue / luminance(blue));
    // Facing it: the ambient π·0.5·blue plus the sun 3·orange.
    const vec3 sum = blue * 0.5f * kPi + orange * 3.0f;
    expect_near(lit_tint(t, scene, facing(vec3(0, 0, 1))), sum / luminance(sum));
}

TEST(LightTint, TwoColouredLightsBlendByTheirUnshadowedTerms) {
    Scene scene;
    const vec3 red(1.0f, 0.0f, 0.0f), green(0.0f, 1.0f, 0.0f);
    scene.add_light(sun(red, vec3(-1, 0, 0), 2.0f));   // lights +x faces
    scene.add_light(sun(green, vec3(0, -1, 0), 2.0f));  // lights +y faces
    scene.set_world(World{vec3(0.0f), 1.0f, false});
    const LightTint t = light_tint(scene);
    EXPECT_EQ(t.kind, LightTint::Kind::PerPoint);
    expect_near(lit_tint(t, scene, facing(vec3(1, 0, 0))), red / luminance(red));
    expect_near(lit_tint(t, scene, facing(vec3(0, 1, 0))), green / luminance(green));
    const vec3 both = lit_tint(t, scene, facing(glm::normalize(vec3(1, 1, 0))));
    const vec3 sum = red * 2.0f + green * 2.0f;  // each light: colour × strength × cos, as Cycles adds them
    expect_near(both, sum / luminance(sum), 1e-4f);
}

TEST(LightTint, ChromaticityOfBlackIsWhite) {
    EXPECT_EQ(chromaticity(vec3(0.0f)), vec3(1.0f));
    EXPECT_NEAR(luminance(chromaticity(vec3(0.3f, 0.1f, 0.9f))), 1.0f, 1e-6f);
}

}  // namespace
}  // namespace celbound
