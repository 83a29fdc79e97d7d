// The many-lights screen of the per-pixel branch and bound (shade/direct_screen.hpp): wherever the float
// bounds' test finds the band decided, the screen must have let it run, or a pixel would cast more rays.
#include "lighting/direct_light.hpp"
#include "shade/direct_screen.hpp"
#include "shade/toon.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

namespace celbound {
namespace {

// The float bounds as shade.cpp's direct_bounds and decided compute them: sums in light order.
bool float_test_decides(const BandRule& rule, float ambient, const std::vector<LightTerm>& terms,
                        const std::vector<std::int8_t>& visible, float indirect_lo, float indirect_hi) {
    float s_lo = 0.0f, s_hi = 0.0f;
    for (std::size_t i = 0; i < terms.size(); ++i) {
        if (visible[i] == 1) s_lo += terms[i].value;
        if (visible[i] != 0) s_hi += terms[i].value;
    }
    const float lo = (ambient + s_lo / kPi) + indirect_lo;
    const float hi = (ambient + s_hi / kPi) + indirect_hi;
    return flat_range(rule, lo, hi);
}

TEST(DirectScreen, LetsTheTestRunWhereverItDecides) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    std::size_t decisions = 0, screened = 0, steps = 0;
    for (int trial = 0; trial < 3000; ++trial) {
        const auto n = static_cast<std::size_t>(DirectScreen::kMinLights + rng() % 200);
        BandRule rule;
        rule.bands = 2 + static_cast<int>(rng() % 7);
        rule.softness = trial % 3 == 0 ? 0.02f * unit(rng) : 0.0f;
        // Terms of mixed magnitudes (a few strong lights among many weak ones), some lights facing away.
        std::vector<LightTerm> terms(n);
        std::vector<std::int8_t> visible(n, -1);
        const float total_target = 2.0f * kPi * unit(rng);
        for (std::size_t i = 0; i < n; ++i) {
            const float u = unit(rng);
            terms[i].value = (u < 0.05f ? 10.0f : 1.0f) * unit(rng) * unit(rng);
            if (unit(rng) < 0.1f) visible[i] = 0;
        }
        float sum = 0.0f;
        for (const LightTerm& t : terms) sum += t.value;
        for (LightTerm& t : terms) t.value *= total_target / std::max(sum, 1e-6f);
        const float ambient = 0.2f * unit(rng);
        const float ind_lo = 0.1f * unit(rng);
        const float ind_hi = ind_lo + (trial % 2 ? 0.0f : 0.02f * unit(rng));
        DirectScreen screen(rule, ambient, terms, visible, ind_lo, ind_hi);
        std::vector<std::uint32_t> order(n);
        std::iota(order.begin(), order.end(), 0u);
        std::shuffle(order.begin(), order.end(), rng);
        const float lit_share = unit(rng);
        for (const std::uint32_t i : order) {
            if (visible[i] != -1) continue;
            visible[i] = unit(rng) < lit_share ? 1 : 0;
            screen.tested(terms[i].value, visible[i] == 1);
            ++steps;
            const bool may = screen.may_decide();
            screened += may ? 0 : 1;
            if (float_test_decides(rule, ambient, terms, visible, ind_lo, ind_hi)) {
                ++decisions;
                ASSERT_TRUE(may) << "trial " << trial << ", light " << i;
            }
        }
    }
    // The property was tested where it matters, and the screen spares most of the tests.
    EXPECT_GT(decisions, 10000u);
    EXPECT_GT(screened, steps / 2);
}

// The float sum in light order drops terms under half an ulp of what it has summed so far; the exact sum
// does not. Here the float bounds decide band 0 while the exact interval reaches over the band edge: the
// screen's slack must cover it.
TEST(DirectScreen, AllowsForTheTermsAFloatSumDrops) {
    BandRule rule;  // two uniform bands: the edge at lighting 0.5
    const std::size_t n = 1001;
    std::vector<LightTerm> terms(n);
    std::vector<std::int8_t> visible(n, -1);
    float big = 0.5f * kPi;  // the largest term whose lighting is a few ulps under the edge
    while (!(big / kPi < 0.5f - 2e-7f)) big = std::nextafter(big, 0.0f);
    terms[0].value = big;
    visible[0] = 1;
    const float ulp = std::nextafter(big, 10.0f) - big;
    for (std::size_t i = 1; i < n; ++i) terms[i].value = 0.25f * ulp;  // each dropped by the float sum
    ASSERT_GT((static_cast<double>(big) + 1000.0 * 0.25 * ulp) / static_cast<double>(kPi), 0.5);
    ASSERT_TRUE(float_test_decides(rule, 0.0f, terms, visible, 0.0f, 0.0f));
    const DirectScreen screen(rule, 0.0f, terms, visible, 0.0f, 0.0f);
    EXPECT_TRUE(screen.may_decide());
}

TEST(DirectScreen, NegativeOrNonFiniteTermsTurnItOff) {
    BandRule rule;
    std::vector<LightTerm> terms(20);
    std::vector<std::int8_t> visible(20, -1);
    terms[3].value = std::numeric_limits<float>::quiet_NaN();
    const DirectScreen nan_screen(rule, 0.1f, terms, visible, 0.0f, 0.0f);
    EXPECT_TRUE(nan_screen.may_decide());
    terms[3].value = -1.0f;
    const DirectScreen negative(rule, 0.1f, terms, visible, 0.0f, 0.0f);
    EXPECT_TRUE(negative.may_decide());
}

}  // namespace
}  // namespace celbound
