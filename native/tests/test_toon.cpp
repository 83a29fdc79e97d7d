// Quantization of lighting into bands, and band colours.
#include "shade/toon.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace celbound {
namespace {


BandRule uniform(int bands) { return band_rule(Material{}, Quantizer::Uniform, bands, 0.05f); }
BandRule tau(float t) { return band_rule(Material{}, Quantizer::Tau, 2, t); }

TEST(UniformBands, FloorTimesBandsClampedToTheTop) {
    const BandRule r = uniform(4);
    EXPECT_EQ(band_of(r, 0.0f), 0);
    EXPECT_EQ(band_of(r, 0.24f), 0);
    EXPECT_EQ(band_of(r, 0.25f), 1);
    EXPECT_EQ(band_of(r, 0.5f), 2);
    EXPECT_EQ(band_of(r, 0.74f), 2);
    EXPECT_EQ(band_of(r, 0.99f), 3);
    EXPECT_EQ(band_of(r, 1.0f), 3);  // L = 1 stays in the top band
    EXPECT_EQ(band_of(r, 7.5f), 3);
    EXPECT_EQ(band_of(r, kInfinity), 3);
    for (int b = 0; b < 4; ++b) EXPECT_FLOAT_EQ(band_value(r, b), static_cast<float>(b) / 3.0f);
    // Against the formula, for several band counts.
    for (int bands = 1; bands <= 9; ++bands) {
        const BandRule rb = uniform(bands);
        for (int k = 0; k <= 1300; ++k) {
            const float l = static_cast<float>(k) / 1000.0f;
            const float q = std::floor(l * static_cast<float>(bands));
            const int expected = static_cast<int>(std::min(q, static_cast<float>(bands - 1)));
            ASSERT_EQ(band_of(rb, l), expected) << "bands " << bands << " L " << l;
        }
        EXPECT_EQ(band_of(rb, 1.0f), bands - 1);
        EXPECT_FLOAT_EQ(band_value(rb, bands - 1), 1.0f);
        EXPECT_FLOAT_EQ(band_value(rb, 0), bands == 1 ? 1.0f : 0.0f);
    }
}

TEST(UniformBands, OneBand) {
    const BandRule r = uniform(1);
    for (float l : {0.0f, 0.5f, 1.0f, 100.0f}) EXPECT_EQ(band_of(r, l), 0);
    EXPECT_FLOAT_EQ(band_value(r, 0), 1.0f);  // the only band is lit
}

TEST(UniformBands, NaNAndNegativeGoToBandZero) {
    for (int bands : {1, 2, 5})
        for (float l : {kNaN, -kNaN, -0.0f, -0.3f, -1.0f, -kInfinity}) EXPECT_EQ(band_of(uniform(bands), l), 0) << l;
}

TEST(TauBands, FloorOfLOverTau) {
    const BandRule r = tau(0.25f);
    EXPECT_EQ(band_of(r, 0.0f), 0);
    EXPECT_EQ(band_of(r, 0.2f), 0);
    EXPECT_EQ(band_of(r, 0.6f), 2);
    EXPECT_EQ(band_of(r, 1.0f), 4);
    EXPECT_EQ(band_of(r, 10.0f), 40);
    EXPECT_FLOAT_EQ(band_value(r, 0), 0.0f);
    EXPECT_FLOAT_EQ(band_value(r, 2), 0.5f);
    EXPECT_FLOAT_EQ(band_value(r, 4), 1.0f);
    EXPECT_FLOAT_EQ(band_value(r, 40), 1.0f);  // clamped to lit
    EXPECT_EQ(band_of(r, kNaN), 0);
    EXPECT_EQ(band_of(r, -2.0f), 0);
    EXPECT_GT(band_of(r, kInfinity), 40);  // huge but no overflow
    EXPECT_GT(band_of(r, 1e30f), 0);
    const BandRule fine = tau(0.05f);
    for (int k = 0; k < 400; ++k) {
        const float l = 0.0037f * static_cast<float>(k);
        EXPECT_EQ(band_of(fine, l), static_cast<int>(std::floor(l / 0.05f))) << l;
    }
}

TEST(ThresholdBands, CountThresholdsAtOrBelowL) {
    Material m;
    m.thresholds = {0.2f, 0.5f, 0.8f};
    const BandRule r = band_rule(m, Quantizer::Uniform, 7, 0.05f);
    ASSERT_NE(r.thresholds, nullptr);
    EXPECT_EQ(band_of(r, 0.0f), 0);
    EXPECT_EQ(band_of(r, 0.1f), 0);
    EXPECT_EQ(band_of(r, 0.2f), 1);  // a value on a threshold belongs to the band above it
    EXPECT_EQ(band_of(r, 0.49f), 1);
    EXPECT_EQ(band_of(r, 0.5f), 2);
    EXPECT_EQ(band_of(r, 0.79f), 2);
    EXPECT_EQ(band_of(r, 0.8f), 3);
    EXPECT_EQ(band_of(r, 100.0f), 3);
    EXPECT_EQ(band_of(r, kNaN), 0);
    EXPECT_EQ(band_of(r, -1.0f), 0);
    for (int b = 0; b <= 3; ++b) EXPECT_FLOAT_EQ(band_value(r, b), static_cast<float>(b) / 3.0f);
    // Thresholds override the quantizer too.
    EXPECT_EQ(band_of(band_rule(m, Quantizer::Tau, 2, 0.01f), 0.6f), 2);
}

TEST(ThresholdBands, NaNAndNegativeLightingGoToBandZeroEvenWithAThresholdAtZero) {
    // band_of's contract (toon.hpp): "0 for anything below the first band or NaN". With a threshold at 0,
    // L = 0 is in band 1, but NaN and negative lighting are below every band.
    Material m;
    m.thresholds = {0.0f, 0.5f};
    const BandRule r = band_rule(m, Quantizer::Uniform, 2, 0.05f);
    EXPECT_EQ(band_of(r, 0.0f), 1);
    EXPECT_EQ(band_of(r, 0.25f), 1);
    EXPECT_EQ(band_of(r, kNaN), 0);
    EXPECT_EQ(band_of(r, -0.5f), 0);
}

TEST(BandRules, MaterialBandsOverrideTheSettings) {
    Material m;
    m.bands = 5;
    const BandRule r = band_rule(m, Quantizer::Uniform, 2, 0.05f);
    EXPECT_EQ(r.bands, 5);
    EXPECT_EQ(band_of(r, 0.9f), 4);
    EXPECT_EQ(band_rule(Material{}, Quantizer::Uniform, 3, 0.05f).bands, 3);
    EXPECT_EQ(band_rule(Material{}, Quantizer::Uniform, 3, 0.05f).thresholds, nullptr);
}

TEST(BandColor, MixesShadeToBaseAndMultipliesTheTexel) {
    Material m;
    m.shade_color = vec3(0.1f, 0.2f, 0.3f);
    m.base_color = vec3(0.9f, 0.8f, 0.7f);
    const vec4 white(1.0f);
    auto near = [](const vec3& a, const vec3& b) {
        EXPECT_NEAR(a.x, b.x, 1e-6f);
        EXPECT_NEAR(a.y, b.y, 1e-6f);
        EXPECT_NEAR(a.z, b.z, 1e-6f);
    };
    near(band_color(m, 0.0f, white), m.shade_color);
    near(band_color(m, 1.0f, white), m.base_color);
    near(band_color(m, 0.5f, white), vec3(0.5f, 0.5f, 0.5f));
    near(band_color(m, 0.25f, white), vec3(0.3f, 0.35f, 0.4f));
    // The texel's rgb multiplies; its alpha is ignored.
    near(band_color(m, 1.0f, vec4(0.5f, 1.0f, 2.0f, 0.0f)), vec3(0.45f, 0.8f, 1.4f));
    near(band_color(m, 0.0f, vec4(0.0f, 0.5f, 1.0f, 0.3f)), vec3(0.0f, 0.1f, 0.3f));
    EXPECT_EQ(default_shade_color(vec3(1.0f, 0.5f, 0.0f)), vec3(0.4f, 0.2f, 0.0f));
}

TEST(BandColor, APaletteGivesEachBandItsColourAndBlendsBetween) {
    Material m;
    m.band_colors = {vec3(0.1f, 0.0f, 0.3f), vec3(0.5f, 0.5f, 0.5f), vec3(1.0f, 0.6f, 0.2f)};
    const vec4 white(1.0f);
    // Three bands (value 0, 0.5, 1): each band's own colour, whatever shade_color and base_color say.
    EXPECT_EQ(band_color(m, 0.0f, white), m.band_colors[0]);
    EXPECT_EQ(band_color(m, 0.5f, white), m.band_colors[1]);
    EXPECT_EQ(band_color(m, 1.0f, white), m.band_colors[2]);
    // Between (a soft edge's ramp): the blend of the two neighbours; out of [0, 1]: the ends.
    const vec3 quarter = band_color(m, 0.25f, white);
    EXPECT_NEAR(quarter.x, 0.3f, 1e-6f);
    EXPECT_NEAR(quarter.z, 0.4f, 1e-6f);
    EXPECT_EQ(band_color(m, 2.0f, white), m.band_colors[2]);
    // The texel multiplies, and the tints blend from the shade's to the lit one's along the value.
    EXPECT_EQ(band_color(m, 1.0f, vec4(0.5f, 0.5f, 0.5f, 1.0f)), m.band_colors[2] * 0.5f);
    EXPECT_EQ(band_color(m, 1.0f, white, vec3(0.0f), vec3(1.0f, 0.5f, 1.0f)), m.band_colors[2] * vec3(1.0f, 0.5f, 1.0f));
}

TEST(Softness, FlatRangesAndRampsAroundEachEdge) {
    Material m;
    m.softness = 0.2f;
    const BandRule r = band_rule(m, Quantizer::Uniform, 2, 0.05f);  // one edge at 0.5, ramp [0.4, 0.6)
    EXPECT_TRUE(flat_range(r, 0.0f, 0.39f));
    EXPECT_FALSE(flat_range(r, 0.0f, 0.41f));
    EXPECT_FALSE(flat_range(r, 0.45f, 0.45f));  // a point on the ramp is not flat
    EXPECT_TRUE(flat_range(r, 0.61f, 5.0f));
    EXPECT_FLOAT_EQ(tone_value(r, 0.3f), 0.0f);
    EXPECT_FLOAT_EQ(tone_value(r, 0.5f), 0.5f);
    EXPECT_NEAR(tone_value(r, 0.45f), 0.15625f, 1e-6f);  // smoothstep(0.25)
    EXPECT_FLOAT_EQ(tone_value(r, 0.7f), 1.0f);
    float last = -1.0f;  // monotone across the ramp
    for (float l = 0.3f; l < 0.7f; l += 0.001f) {
        const float v = tone_value(r, l);
        EXPECT_GE(v, last);
        last = v;
    }
    EXPECT_EQ(tone_value(r, kNaN), 0.0f);
}

TEST(Softness, ZeroIsTheHardRule) {
    for (const BandRule& r : {uniform(3), tau(0.25f)})
        for (float l = -0.5f; l < 2.0f; l += 0.01f) {
            EXPECT_EQ(flat_range(r, l, l), true);
            EXPECT_EQ(tone_value(r, l), band_value(r, band_of(r, l)));
            EXPECT_EQ(flat_range(r, l, l + 0.01f), band_of(r, l) == band_of(r, l + 0.01f));
        }
}

TEST(Softness, ThresholdsAndTauEdges) {
    Material m;
    m.thresholds = {0.2f, 0.5f};
    m.softness = 0.1f;
    const BandRule r = band_rule(m, Quantizer::Uniform, 2, 0.05f);
    EXPECT_FLOAT_EQ(band_edge(r, 0), 0.2f);
    EXPECT_FLOAT_EQ(band_edge(r, 1), 0.5f);
    EXPECT_EQ(band_edge(r, 2), kInfinity);
    EXPECT_FLOAT_EQ(tone_value(r, 0.2f), 0.25f);  // half-way between 0 and 1/2
    EXPECT_TRUE(flat_range(r, 0.26f, 0.44f));
    Material soft;
    soft.softness = 0.1f;
    const BandRule t = band_rule(soft, Quantizer::Tau, 2, 0.25f);
    EXPECT_FLOAT_EQ(band_edge(t, 1), 0.5f);
    EXPECT_FLOAT_EQ(tone_value(t, 0.5f), 0.375f);
}

}  // namespace
}  // namespace celbound
