// Lights in Blender's units: what each delivers to a point, the spot cone, and validation.
#include "celbound/errors.hpp"
#include "celbound/light.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace celbound {
namespace {


void expect_vec_near(const vec3& a, const vec3& b, float tol) {
    EXPECT_NEAR(a.x, b.x, tol);
    EXPECT_NEAR(a.y, b.y, tol);
    EXPECT_NEAR(a.z, b.z, tol);
}

Light make(LightType type, float energy, const vec3& position = vec3(0.0f), const vec3& direction = vec3(0, 0, -1)) {
    Light l;
    l.type = type;
    l.energy = energy;
    l.position = position;
    l.direction = direction;
    return validated(l);
}

TEST(SunLight, IrradianceIsStrengthTimesLuminance) {
    Light l;
    l.type = LightType::Sun;
    l.energy = 3.0f;
    l.color = vec3(1.0f, 0.5f, 0.25f);
    l.direction = vec3(0, 0, -2);  // not unit: validated() normalises it
    l = validated(l);
    expect_vec_near(l.direction, vec3(0, 0, -1), 1e-7f);
    for (const vec3& p : {vec3(0.0f), vec3(100, -40, 3), vec3(-1e4f)}) {
        const LightSample s = sample_light(l, p);
        expect_vec_near(s.to_light, vec3(0, 0, 1), 1e-7f);
        EXPECT_TRUE(std::isinf(s.distance));
        EXPECT_NEAR(s.irradiance, 3.0f * (0.2126f + 0.7152f * 0.5f + 0.0722f * 0.25f), 1e-6f);
    }
    Light slanted = make(LightType::Sun, kPi, vec3(0.0f), vec3(1, -1, -1));
    const LightSample s = sample_light(slanted, vec3(2, 3, 4));
    expect_vec_near(s.to_light, -glm::normalize(vec3(1, -1, -1)), 1e-6f);
    EXPECT_NEAR(s.irradiance, kPi, 1e-6f);  // white: luminance 1
}

TEST(PointLight, InverseSquareFalloff) {
    const Light l = make(LightType::Point, 100.0f, vec3(1, 2, 3));
    for (const vec3& p : {vec3(1, 2, 1), vec3(4, 6, 3), vec3(-5, 2, 3), vec3(1.5f, 2.5f, 3.5f)}) {
        const vec3 offset = vec3(1, 2, 3) - p;
        const float d = glm::length(offset);
        const LightSample s = sample_light(l, p);
        EXPECT_NEAR(s.distance, d, 1e-5f * d);
        expect_vec_near(s.to_light, offset / d, 1e-6f);
        EXPECT_NEAR(s.irradiance, 100.0f / (4.0f * kPi * d * d), 1e-6f * s.irradiance);
    }
    // Direction does not matter for a point light; the colour counts by its luminance.
    Light red = make(LightType::Point, 100.0f, vec3(0.0f), vec3(1, 0, 0));
    red.color = vec3(1, 0, 0);
    EXPECT_NEAR(sample_light(red, vec3(0, 0, -2)).irradiance, 0.2126f * 100.0f / (16.0f * kPi), 1e-6f);
    // A point on the light itself receives nothing (and no NaN).
    const LightSample on = sample_light(l, vec3(1, 2, 3));
    EXPECT_EQ(on.irradiance, 0.0f);
    EXPECT_FALSE(std::isnan(on.to_light.x));
}

TEST(SpotLight, PointFalloffTimesTheCone) {
    Light l;
    l.type = LightType::Spot;
    l.energy = 50.0f;
    l.position = vec3(0, 0, 4);
    l.direction = vec3(0, 0, -1);
    l.spot_size = kPi / 3.0f;  // 60°: the cone's half angle is 30°
    l.spot_blend = 0.2f;
    l = validated(l);
    const float cos_half = std::cos(kPi / 6.0f);
    const float spread = (1.0f - cos_half) * 0.2f;
    // Straight below: well inside, factor 1, the point light's irradiance.
    EXPECT_FLOAT_EQ(spot_factor(l, 1.0f), 1.0f);
    EXPECT_NEAR(sample_light(l, vec3(0, 0, 0)).irradiance, 50.0f / (4.0f * kPi * 16.0f), 1e-6f);
    // Outside the cone (45° off axis): nothing.
    EXPECT_EQ(sample_light(l, vec3(4, 0, 0)).irradiance, 0.0f);
    EXPECT_EQ(spot_factor(l, std::cos(0.6f)), 0.0f);
    EXPECT_EQ(spot_factor(l, cos_half), 0.0f);
    EXPECT_EQ(spot_factor(l, -1.0f), 0.0f);
    // In the blend region: smoothstep of (cos - cos_half) / spread.
    for (float x : {0.1f, 0.25f, 0.5f, 0.75f, 0.9f}) {
        const float c = cos_half + x * spread;
        EXPECT_NEAR(spot_factor(l, c), x * x * (3.0f - 2.0f * x), 2e-4f) << x;
    }
    // Through sample_light, at a point whose angle to the axis falls halfway in the blend.
    const float c = cos_half + 0.5f * spread;
    const float angle = std::acos(c);
    const vec3 p = vec3(0, 0, 4) + 3.0f * vec3(std::sin(angle), 0.0f, -std::cos(angle));
    EXPECT_NEAR(sample_light(l, p).irradiance, 0.5f * 50.0f / (4.0f * kPi * 9.0f), 2e-4f * 50.0f / (4.0f * kPi * 9.0f));
    // Just past the blend region: full strength.
    EXPECT_FLOAT_EQ(spot_factor(l, cos_half + 1.01f * spread), 1.0f);
    // Monotone in the angle.
    float last = 0.0f;
    for (int k = 0; k <= 1000; ++k) {
        const float f = spot_factor(l, cos_half - 0.01f + (1.0f - cos_half + 0.01f) * static_cast<float>(k) / 1000.0f);
        EXPECT_GE(f, last);
        EXPECT_GE(f, 0.0f);
        EXPECT_LE(f, 1.0f);
        last = f;
    }
}

TEST(SpotLight, HardEdgeWithoutBlend) {
    Light l;
    l.type = LightType::Spot;
    l.spot_size = 1.0f;
    l.spot_blend = 0.0f;
    l = validated(l);
    const float cos_half = std::cos(0.5f);
    EXPECT_EQ(spot_factor(l, cos_half + 1e-6f), 1.0f);
    EXPECT_EQ(spot_factor(l, cos_half - 1e-6f), 0.0f);
    EXPECT_EQ(spot_factor(l, 1.0f), 1.0f);
}

TEST(SpotLight, ScaledObjectLightsAnEllipse) {
    // Cone half angle 20°, hard edge, pointing down; the object scaled (2, 0.7, 1) along its X, Y, Z: the
    // edge lies where the direction, divided by the scale in the light's frame, is 20° off the axis, so at
    // tan θ = 2 tan 20° along X and 0.7 tan 20° along Y.
    Light l;
    l.type = LightType::Spot;
    l.energy = 100.0f;
    l.position = vec3(0, 0, 5);
    l.direction = vec3(0, 0, -1);
    l.spot_size = 2.0f * 0.349066f;
    l.spot_blend = 0.0f;
    l.axis_x = vec3(1, 0, 0);
    l.spot_scale = vec3(2.0f, 0.7f, 1.0f);
    l = validated(l);
    const float t = std::tan(0.349066f);
    const auto lit = [&](float x, float y) { return sample_light(l, vec3(x, y, 0.0f)).irradiance > 0.0f; };
    EXPECT_TRUE(lit(5.0f * 2.0f * t * 0.98f, 0.0f));
    EXPECT_FALSE(lit(5.0f * 2.0f * t * 1.02f, 0.0f));
    EXPECT_TRUE(lit(0.0f, 5.0f * 0.7f * t * 0.98f));
    EXPECT_FALSE(lit(0.0f, 5.0f * 0.7f * t * 1.02f));
    EXPECT_FALSE(lit(0.0f, 5.0f * t));  // inside the unscaled circle, outside the ellipse
    // The frame is the object's: axis_x along world Y swaps the ellipse.
    Light turned = l;
    turned.axis_x = vec3(0, 1, 0);
    turned = validated(turned);
    EXPECT_TRUE(sample_light(turned, vec3(0.0f, 5.0f * 2.0f * t * 0.98f, 0.0f)).irradiance > 0.0f);
    EXPECT_FALSE(sample_light(turned, vec3(5.0f * 0.7f * t * 1.02f, 0.0f, 0.0f)).irradiance > 0.0f);
    // The Z scale narrows the cone along both axes; a uniform scale changes no bit.
    Light deep = l;
    deep.spot_scale = vec3(2.0f, 2.0f, 2.0f);
    Light plain = l;
    plain.spot_scale = vec3(1.0f);
    std::mt19937 rng(7);
    for (int k = 0; k < 200; ++k) {
        const vec3 d = test::random_unit(rng);
        EXPECT_EQ(spot_cosine(deep, d), glm::dot(l.direction, d));
        EXPECT_EQ(spot_cosine(plain, d), glm::dot(l.direction, d));
    }
    Light tall = l;
    tall.spot_scale = vec3(1.0f, 1.0f, 2.0f);
    EXPECT_NEAR(spot_cosine(tall, glm::normalize(vec3(1, 0, -1))), 1.0f / std::sqrt(5.0f), 1e-6f);  // tan θ' = 2
}

TEST(AreaLight, CosineAtTheLightOverPiDSquared) {
    const Light l = make(LightType::Area, 40.0f, vec3(0, 0, 5), vec3(0, 0, -1));
    // Straight below: cos = 1.
    LightSample s = sample_light(l, vec3(0.0f));
    EXPECT_NEAR(s.irradiance, 40.0f / (kPi * 25.0f), 1e-6f);
    expect_vec_near(s.to_light, vec3(0, 0, 1), 1e-7f);
    EXPECT_NEAR(s.distance, 5.0f, 1e-6f);
    // Off to the side: the light's own cosine.
    s = sample_light(l, vec3(3, 0, 0));
    const float d2 = 34.0f;
    EXPECT_NEAR(s.irradiance, 40.0f * (5.0f / std::sqrt(d2)) / (kPi * d2), 1e-6f);
    // Behind the light, and level with it: nothing.
    EXPECT_EQ(sample_light(l, vec3(0, 0, 10)).irradiance, 0.0f);
    EXPECT_EQ(sample_light(l, vec3(2, 3, 5)).irradiance, 0.0f);
}

// The exact term by brute force: midpoint quadrature of L ∫ max(0, n·ω) cos θ_light / r² dA over the
// shape's area, in double, on a fine grid of the light's local rectangle (round shapes keep the cells whose
// centre lies inside).
double quadrature_term(const Light& l, const vec3& point, const vec3& normal, int cells = 1200) {
    const double sx = l.size_x;
    const double sy = (l.shape == AreaShape::Square || l.shape == AreaShape::Disk) ? sx : l.size_y;
    const bool round = l.shape == AreaShape::Disk || l.shape == AreaShape::Ellipse;
    const glm::dvec3 dir(l.direction), x(l.axis_x), y = glm::cross(-dir, x), p(point), n(normal);
    const double area = round ? kPi * sx * sy / 4.0 : sx * sy;
    const double radiance = l.energy * luminance(l.color) / (kPi * area);
    const double du = sx / cells, dv = sy / cells;
    double sum = 0.0;
    for (int i = 0; i < cells; ++i) {
        for (int j = 0; j < cells; ++j) {
            const double u = -0.5 * sx + (i + 0.5) * du, v = -0.5 * sy + (j + 0.5) * dv;
            if (round && (4.0 * u * u / (sx * sx) + 4.0 * v * v / (sy * sy)) > 1.0) continue;
            const glm::dvec3 q = glm::dvec3(l.position) + x * u + y * v - p;
            const double r2 = glm::dot(q, q), r = std::sqrt(r2);
            const double cos_n = glm::dot(n, q) / r, cos_l = -glm::dot(dir, q) / r;
            if (cos_n > 0.0 && cos_l > 0.0) sum += cos_n * cos_l / r2 * du * dv;
        }
    }
    return radiance * sum;
}

Light area(AreaShape shape, float energy, float sx, float sy, const vec3& position, const vec3& direction,
           const vec3& axis_x = vec3(1, 0, 0)) {
    Light l;
    l.type = LightType::Area;
    l.shape = shape;
    l.energy = energy;
    l.size_x = sx;
    l.size_y = sy;
    l.position = position;
    l.direction = direction;
    l.axis_x = axis_x;
    return validated(l);
}

float exact_term(const Light& l, const vec3& p, const vec3& n) {
    return light_term_value(l, sample_light(l, p), p, n);
}

TEST(AreaLight, SquareOnAxisIsLambertsClosedForm) {
    // A 1 m square of 100 W, 2 m above: four corner rectangles of the parallel-plate form factor
    // F = (1/2π)[X/√(1+X²) atan(Y/√(1+X²)) + Y/√(1+Y²) atan(X/√(1+Y²))], X = Y = 0.25; E = π·L·4F.
    const Light l = area(AreaShape::Square, 100.0f, 1.0f, 1.0f, vec3(0, 0, 2), vec3(0, 0, -1));
    const double X = 0.25, s = X / std::sqrt(1.0 + X * X);
    const double F = (2.0 * s * std::atan(s)) / (2.0 * kPi);
    const double E = kPi * (100.0 / kPi) * 4.0 * F;
    EXPECT_NEAR(exact_term(l, vec3(0.0f), vec3(0, 0, 1)) / E, 1.0, 1e-6);
    // The lighting term L = E/π: 2.3389 against Cycles 4.5's 2.3345 (issue 17), the point approximation's 2.533.
    EXPECT_NEAR(E / kPi, 2.3389, 1e-4);
}

TEST(AreaLight, DiskOnAxisIsExact) {
    // ∫ cos dω of a disk of radius a at height h on its axis is π a²/(h² + a²): E = P / (π (h² + a²)).
    for (const float h : {0.05f, 0.5f, 2.0f, 20.0f}) {
        const Light l = area(AreaShape::Disk, 50.0f, 1.0f, 1.0f, vec3(0, 0, h), vec3(0, 0, -1));
        const double E = 50.0 / (kPi * (double(h) * h + 0.25));
        EXPECT_NEAR(exact_term(l, vec3(0.0f), vec3(0, 0, 1)) / E, 1.0, 1e-4) << h;
    }
}

TEST(AreaLight, EveryShapeMatchesQuadratureNearAndFar) {
    const vec3 tilted = glm::normalize(vec3(0.3f, -0.2f, 1.0f));
    const vec3 sideways = glm::normalize(vec3(1.0f, 0.0f, 0.05f));  // the horizon cuts the light
    const vec3 axis = glm::normalize(vec3(1.0f, 1.0f, 0.0f));       // a rotated rectangle
    for (const AreaShape shape : {AreaShape::Square, AreaShape::Rectangle, AreaShape::Disk, AreaShape::Ellipse}) {
        const Light l = area(shape, 80.0f, 1.2f, 0.6f, vec3(0.1f, 0.0f, 1.0f), glm::normalize(vec3(0.2f, 0, -1)), axis);
        for (const vec3& p : {vec3(0.0f), vec3(1.0f, 0.0f, 0.0f), vec3(0.3f, 0.2f, 0.7f), vec3(0.5f, -0.4f, 0.9f),
                              vec3(-3.0f, 2.0f, -1.0f)}) {
            for (const vec3& n : {vec3(0, 0, 1), tilted, sideways}) {
                const double want = quadrature_term(l, p, n);
                const double got = exact_term(l, p, n);
                if (want < 1e-3) {
                    EXPECT_NEAR(got, want, 2e-4) << int(shape);
                } else {
                    // The grid's own error is ~1e-4; the polygons are better than 1e-3.
                    EXPECT_NEAR(got / want, 1.0, 1e-3) << int(shape) << " at " << p.x << "," << p.y << "," << p.z;
                }
            }
        }
    }
}

TEST(AreaLight, FarAwayItIsThePointApproximationAndItIsOneSided) {
    const Light l = area(AreaShape::Rectangle, 40.0f, 0.5f, 0.2f, vec3(0, 0, 50), vec3(0, 0, -1));
    const vec3 p(3.0f, 0.0f, 0.0f);
    const LightSample s = sample_light(l, p);
    EXPECT_NEAR(exact_term(l, p, vec3(0, 0, 1)) / (glm::dot(vec3(0, 0, 1), s.to_light) * s.irradiance), 1.0, 1e-4);
    EXPECT_EQ(exact_term(l, vec3(0, 0, 60), vec3(0, 0, -1)), 0.0f);  // behind the light
    EXPECT_EQ(exact_term(l, vec3(0, 0, 0), vec3(0, 0, -1)), 0.0f);   // facing away
    // Zero size: the point approximation, as before.
    const Light dot = area(AreaShape::Square, 40.0f, 0.0f, 0.0f, vec3(0, 0, 5), vec3(0, 0, -1));
    EXPECT_NEAR(exact_term(dot, vec3(0.0f), vec3(0, 0, 1)), 40.0f / (kPi * 25.0f), 1e-6f);
}

TEST(LightValidation, NormalisesAndRejects) {
    Light l;
    l.type = LightType::Spot;
    l.direction = vec3(3, 0, 4);
    expect_vec_near(validated(l).direction, vec3(0.6f, 0, 0.8f), 1e-7f);
    auto rejects = [](auto change) {
        Light x;
        change(x);
        EXPECT_THROW(validated(x), InvalidArgument);
    };
    rejects([](Light& x) { x.energy = -1.0f; });
    rejects([](Light& x) { x.energy = kNaN; });
    rejects([](Light& x) { x.energy = kInfinity; });
    rejects([](Light& x) { x.color = vec3(1, kNaN, 1); });
    rejects([](Light& x) { x.color = vec3(1, -0.5f, 1); });
    rejects([](Light& x) { x.position = vec3(kInfinity, 0, 0); });
    rejects([](Light& x) { x.direction = vec3(0.0f); });
    rejects([](Light& x) { x.direction = vec3(kNaN, 0, -1); });
    rejects([](Light& x) { x.angle = -0.1f; });
    rejects([](Light& x) { x.radius = -1.0f; });
    rejects([](Light& x) { x.spot_size = 0.0f; });
    rejects([](Light& x) { x.spot_size = 4.0f; });
    rejects([](Light& x) { x.spot_blend = 1.5f; });
    rejects([](Light& x) { x.spot_blend = kNaN; });
    rejects([](Light& x) { x.size_x = -2.0f; });
    rejects([](Light& x) { x.spot_scale = vec3(1.0f, 0.0f, 1.0f); });
    rejects([](Light& x) { x.spot_scale = vec3(1.0f, 1.0f, -1.0f); });
    rejects([](Light& x) { x.spot_scale = vec3(kNaN, 1.0f, 1.0f); });
    rejects([](Light& x) { x.spot_scale = vec3(1.0f, kInfinity, 1.0f); });
    Light zero;
    zero.energy = 0.0f;
    EXPECT_NO_THROW(validated(zero));
}

}  // namespace
}  // namespace celbound
