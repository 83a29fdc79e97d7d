// Soundness of the bounds pruning relies on: every sampled point and normal of a region gives a light
// term inside the region's interval; cones hold what they claim to hold.
#include "bounds/float_rounding.hpp"
#include "bounds/light_bounds.hpp"
#include "celbound/cone.hpp"
#include "shade/shade.hpp"
#include "test_support.hpp"

#include <gtest/gtest.h>

#include <random>

namespace celbound {
namespace {

using test::random_in_box;
using test::random_unit;

// A unit vector within `half_angle` of `axis`, drawn uniformly in angle (reaching the rim often).
vec3 random_in_cone(std::mt19937& rng, const vec3& axis, float half_angle) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const float theta = half_angle * std::sqrt(u(rng));
    const float phi = 2.0f * kPi * u(rng);
    vec3 t, b;
    orthonormal_basis(axis, t, b);
    return glm::normalize(axis * std::cos(theta) + (t * std::cos(phi) + b * std::sin(phi)) * std::sin(theta));
}

// Sample s of a region (a box whose normals lie in `cone`): its eight corners first and then random points,
// since the extremes of the bounds sit at corners and faces; every third sample takes the cone's axis.
SurfacePoint sample_of_region(std::mt19937& rng, const Bounds3& box, const NormalCone& cone, int s) {
    SurfacePoint p{};
    p.position = s < 8 ? vec3((s & 1) ? box.hi.x : box.lo.x, (s & 2) ? box.hi.y : box.lo.y, (s & 4) ? box.hi.z : box.lo.z)
                       : random_in_box(rng, box.lo, box.hi);
    p.shading_normal = s % 3 == 0 ? cone.axis : random_in_cone(rng, cone.axis, cone.half_angle);
    p.geometric_normal = p.shading_normal;
    return p;
}

Light random_light(std::mt19937& rng, int type) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    Light l;
    l.type = static_cast<LightType>(type);
    l.energy = 1.0f + 1000.0f * u(rng);
    l.color = vec3(0.2f + u(rng), 0.2f + u(rng), 0.2f + u(rng));
    l.position = random_in_box(rng, vec3(-6.0f), vec3(6.0f));
    l.direction = random_unit(rng);
    l.spot_size = 0.1f + 2.9f * u(rng);
    l.spot_blend = u(rng) < 0.3f ? 0.0f : u(rng);
    l.shape = static_cast<AreaShape>(static_cast<int>(4.0f * u(rng)) % 4);
    l.size_x = u(rng) < 0.1f ? 0.0f : 4.0f * u(rng) * u(rng);
    l.size_y = 4.0f * u(rng) * u(rng);
    l.axis_x = random_unit(rng);
    return validated(l);
}

// A random box (a point now and then) and normal cone (a single normal now and then): the light's term at
// 64 points and normals sampled over them lies inside its interval. Counts the samples and the lit ones.
void expect_samples_inside(std::mt19937& rng, const Light& light, int trial, int& checked, int& nonzero) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const vec3 c = random_in_box(rng, vec3(-4.0f), vec3(4.0f));
    const vec3 half = random_in_box(rng, vec3(0.0f), vec3(trial % 7 == 0 ? 0.0f : 1.5f));
    const Bounds3 box{c - half, c + half};
    const NormalCone cone{random_unit(rng), (trial % 5 == 0) ? 0.0f : 1.6f * u(rng) * u(rng)};
    const Interval bound = light_term_bounds(light, box, cone);
    ASSERT_LE(bound.lo, bound.hi);
    for (int s = 0; s < 64; ++s) {
        const SurfacePoint p = sample_of_region(rng, box, cone, s);
        const float value = light_term(light, p).value;
        ASSERT_GE(static_cast<double>(value), bound.lo) << "trial " << trial << " type " << static_cast<int>(light.type);
        ASSERT_LE(static_cast<double>(value), bound.hi) << "trial " << trial << " type " << static_cast<int>(light.type);
        ++checked;
        nonzero += value > 0.0f;
    }
}

TEST(LightBounds, EverySampledPointAndNormalLiesInsideTheNodeInterval) {
    std::mt19937 rng(1234);
    int checked = 0, nonzero = 0;
    for (int trial = 0; trial < 4000; ++trial) {
        expect_samples_inside(rng, random_light(rng, trial % 4), trial, checked, nonzero);
        if (HasFatalFailure()) return;
    }
    EXPECT_GT(checked, 200000);
    EXPECT_GT(nonzero, checked / 10);  // the property is not vacuous
}

// Spots whose object is scaled unevenly (elliptical cones, up to 30:1 between the axes, and extreme ratios
// where the bound may give up): the same property.
TEST(LightBounds, ScaledSpotsKeepEverySampleInsideTheNodeInterval) {
    std::mt19937 rng(4321);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    int checked = 0, nonzero = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        Light light = random_light(rng, static_cast<int>(LightType::Spot));
        const float range = trial % 50 == 0 ? 60.0f : 5.0f;  // now and then ratios up to 2^60
        const auto scale = [&]() { return std::exp2(range * (u(rng) - 0.5f)); };
        light.spot_scale = vec3(scale(), scale(), trial % 3 == 0 ? 1.0f : scale());
        expect_samples_inside(rng, validated(light), trial, checked, nonzero);
        if (HasFatalFailure()) return;
    }
    EXPECT_GT(nonzero, checked / 20);  // the property is not vacuous
}

// Area lights large and close: the exact polygon term stays inside the node interval, for boxes beside,
// under and touching the light, and the bounce bound's largest irradiance holds too.
TEST(LightBounds, AreaLightsCloseAndLargeStayInsideTheInterval) {
    std::mt19937 rng(4321);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    int checked = 0, nonzero = 0, lower = 0;
    for (int trial = 0; trial < 6000; ++trial) {
        Light light = random_light(rng, static_cast<int>(LightType::Area));
        light.size_x = 0.2f + 5.0f * u(rng);
        light.size_y = 0.2f + 5.0f * u(rng);
        light.position = random_in_box(rng, vec3(-1.0f), vec3(1.0f));
        const vec3 c = light.position + random_in_box(rng, vec3(-2.5f), vec3(2.5f)) * (trial % 3 == 0 ? 0.3f : 1.0f);
        const vec3 half = random_in_box(rng, vec3(0.0f), vec3(trial % 7 == 0 ? 0.0f : 0.8f * u(rng)));
        const Bounds3 box{c - half, c + half};
        const NormalCone cone{random_unit(rng), (trial % 5 == 0) ? 0.0f : 1.6f * u(rng) * u(rng)};
        const Interval bound = light_term_bounds(light, box, cone);
        ASSERT_LE(bound.lo, bound.hi);
        lower += bound.lo > 0.0;
        const double d_min = std::sqrt(squared_distance_range(box, light.position).lo);
        const double e_max = max_irradiance(light, d_min);
        for (int s = 0; s < 48; ++s) {
            const SurfacePoint p = sample_of_region(rng, box, cone, s);
            const float value = light_term(light, p).value;
            ASSERT_GE(static_cast<double>(value), bound.lo) << "trial " << trial;
            ASSERT_LE(static_cast<double>(value), bound.hi) << "trial " << trial;
            ASSERT_LE(static_cast<double>(value), e_max) << "trial " << trial;
            ++checked;
            nonzero += value > 0.0f;
        }
    }
    EXPECT_GT(nonzero, checked / 5);
    EXPECT_GT(lower, 50);  // the lower bound is not always 0 (96 of 6000 boxes, close lights are wide)
}

// Area lights small for their distance (sizes from 1e-30 to 1e-2 of it, both sides of the far field):
// the term stays inside the node interval, and within 1e-6 of the far-field value A·cos θ·cos θ_light·L / d²
// where the light is under 3e-4 of its distance across and well above the surface's horizon. Lambert's edge sum alone cancelled there (a
// relative error of about 1e-16 · (d / size)²): a light 1e-8 across at 5 m lit nothing, one 1e-30 across
// lit every pixel's bound and no pixel.
TEST(LightBounds, AreaLightsSmallAndFarKeepTheirValue) {
    std::mt19937 rng(77);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    int checked = 0, compared = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        Light light = random_light(rng, static_cast<int>(LightType::Area));
        const vec3 c = random_in_box(rng, vec3(-4.0f), vec3(4.0f));
        const float distance = glm::length(light.position - c);
        const float ratio = std::pow(10.0f, -30.0f + 28.0f * u(rng));
        light.size_x = distance * ratio;
        light.size_y = distance * ratio * (0.5f + u(rng));
        light = validated(light);
        const vec3 half = random_in_box(rng, vec3(0.0f), vec3(trial % 3 == 0 ? 0.0f : 0.5f));
        const Bounds3 box{c - half, c + half};
        const NormalCone cone{random_unit(rng), (trial % 5 == 0) ? 0.0f : 1.2f * u(rng) * u(rng)};
        const Interval bound = light_term_bounds(light, box, cone);
        for (int s = 0; s < 16; ++s) {
            const SurfacePoint p = sample_of_region(rng, box, cone, s);
            const float value = light_term(light, p).value;
            ASSERT_GE(static_cast<double>(value), bound.lo) << "trial " << trial << " ratio " << ratio;
            ASSERT_LE(static_cast<double>(value), bound.hi) << "trial " << trial << " ratio " << ratio;
            ++checked;
            const glm::dvec3 to_light = glm::dvec3(light.position) - glm::dvec3(p.position);
            const double d = glm::length(to_light);
            const double cos_n = glm::dot(glm::dvec3(p.shading_normal), to_light) / d;
            const double cos_l = -glm::dot(glm::dvec3(light.direction), to_light) / d;
            // Near a horizon the polygon's clipped part counts; above 3e-4 of the distance, its (size / d)².
            if (cos_n < 0.1 || cos_l < 0.1 || std::max(light.size_x, light.size_y) > 3e-4 * d) continue;
            const double far = area_radiance(light) * area_of(light) * cos_n * cos_l / (d * d);
            EXPECT_NEAR(value / far, 1.0, 1e-6) << "trial " << trial << " ratio " << ratio;
            ++compared;
        }
    }
    EXPECT_GT(compared, checked / 10);
}

TEST(LightBounds, SunIntervalIsTightForANarrowCone) {
    Light sun;
    sun.type = LightType::Sun;
    sun.energy = 2.0f;
    sun.direction = glm::normalize(vec3(0.0f, -1.0f, -1.0f));
    const Interval b = light_term_bounds(validated(sun), Bounds3{vec3(-1.0f), vec3(1.0f)},
                                         NormalCone{vec3(0.0f, 0.0f, 1.0f), 0.0f});
    EXPECT_NEAR(b.lo, 2.0 * std::sqrt(0.5), 1e-3);
    EXPECT_NEAR(b.hi, 2.0 * std::sqrt(0.5), 1e-3);
}

TEST(LightBounds, PointLightInsideTheBoxIsUnbounded) {
    Light point;
    point.type = LightType::Point;
    point.energy = 100.0f;
    point.position = vec3(0.0f);
    const Interval b =
        light_term_bounds(validated(point), Bounds3{vec3(-1.0f), vec3(1.0f)}, NormalCone{vec3(0, 0, 1), 0.2f});
    EXPECT_EQ(b.lo, 0.0);
    EXPECT_TRUE(std::isinf(b.hi));
}

TEST(NormalCone, MergeHoldsBothCones) {
    std::mt19937 rng(99);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int trial = 0; trial < 2000; ++trial) {
        const NormalCone a{random_unit(rng), 1.2f * u(rng)};
        const NormalCone b{random_unit(rng), 1.2f * u(rng)};
        const NormalCone m = merge(a, b);
        for (int s = 0; s < 32; ++s) {
            const vec3 da = random_in_cone(rng, a.axis, a.half_angle);
            const vec3 db = random_in_cone(rng, b.axis, b.half_angle);
            if (m.half_angle < kPi) {
                EXPECT_LE(angle_between(m.axis, da), m.half_angle + 1e-5f);
                EXPECT_LE(angle_between(m.axis, db), m.half_angle + 1e-5f);
            }
        }
    }
}

TEST(NormalCone, TransformedConeHoldsTransformedNormals) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    int bounded = 0;
    for (int trial = 0; trial < 2000; ++trial) {
        mat3 linear(1.0f);
        for (int c = 0; c < 3; ++c) linear[c] = random_in_box(rng, vec3(-1.0f), vec3(1.0f)) + vec3(c == 0, c == 1, c == 2) * 1.5f;
        if (std::abs(glm::determinant(linear)) < 0.05f) continue;
        const mat3 normal_matrix = glm::transpose(glm::inverse(linear));
        const NormalCone cone{random_unit(rng), 0.8f * u(rng)};
        const NormalCone world = transform_cone(normal_matrix, condition_number(normal_matrix), cone);
        if (world.half_angle >= kPi) continue;
        ++bounded;
        for (int s = 0; s < 32; ++s) {
            const vec3 n = glm::normalize(normal_matrix * random_in_cone(rng, cone.axis, cone.half_angle));
            EXPECT_LE(angle_between(world.axis, n), world.half_angle + 1e-5f);
        }
    }
    EXPECT_GT(bounded, 200);
}

TEST(NormalCone, ConditionNumberOfRotationAndScale) {
    EXPECT_NEAR(condition_number(mat3(1.0f)), 1.0f, 1e-4f);
    const mat3 s = glm::mat3(glm::vec3(2, 0, 0), glm::vec3(0, 1, 0), glm::vec3(0, 0, 0.5f));
    EXPECT_NEAR(condition_number(s), 4.0f, 1e-3f);
    EXPECT_TRUE(std::isinf(condition_number(mat3(0.0f))));
}

TEST(BounceBound, CompletedSumBoundsTheFloatSum) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int trial = 0; trial < 10000; ++trial) {
        const int n = 1 + trial % 64;
        const float bound = 0.1f + 10.0f * u(rng);
        float sum = 0.0f;
        for (int k = 0; k < n; ++k) sum += bound * (u(rng) < 0.5f ? 1.0f : u(rng));
        EXPECT_LE(static_cast<double>(sum), completed_sum_bound(0.0, n, bound));
    }
    EXPECT_LE(static_cast<double>(float_below(0.1)), 0.1);
    EXPECT_GE(static_cast<double>(float_above(0.1)), 0.1);
}

}  // namespace
}  // namespace celbound
