// A screen for the per-pixel branch and bound's test after each shadow ray, for points of many lights.
// The test sums every light's term again (direct_bounds: the float sums in light order that the plain
// evaluation makes), so a point of L lights whose rays go on until the band is decided costs O(L²). The
// screen keeps the sums of the lit and of the not-shadowed terms in double, updated per ray, and a bound on
// how far the float bounds can lie from them; it answers false only where the float test cannot pass, so
// the test runs where it may, and every decision, ray and counter stays the same.
#pragma once

#include "lighting/direct_light.hpp"
#include "shade/toon.hpp"

#include <cstdint>
#include <vector>

namespace celbound {

class DirectScreen {
public:
    // From here on the screen is worth its set-up (few lights: the test itself is as cheap).
    static constexpr std::size_t kMinLights = 16;

    // visible: 1 lit, 0 shadowed or facing away, −1 untested (shade.cpp). Unusable (every answer true)
    // where a term is negative or not finite, for which the rounding bound below does not hold.
    DirectScreen(const BandRule& rule, float ambient, const std::vector<LightTerm>& terms,
                 const std::vector<std::int8_t>& visible, float indirect_lo, float indirect_hi);

    // An untested light's shadow ray answered.
    void tested(float term, bool lit) {
        if (lit) lit_ += term;
        else not_shadowed_ -= term;
    }

    // False only where the float bounds' test (shade.cpp, decided) cannot find the band decided.
    bool may_decide() const;

private:
    const BandRule& rule_;
    double ambient_, indirect_lo_, indirect_hi_;
    double lit_ = 0.0, not_shadowed_ = 0.0;
    double slack_ = 0.0;
    bool usable_ = true;
};

}  // namespace celbound
