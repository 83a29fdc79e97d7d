#include "shade/direct_screen.hpp"

#include "bounds/float_rounding.hpp"

#include <cmath>

namespace celbound {

DirectScreen::DirectScreen(const BandRule& rule, float ambient, const std::vector<LightTerm>& terms,
                           const std::vector<std::int8_t>& visible, float indirect_lo, float indirect_hi)
    : rule_(rule), ambient_(ambient), indirect_lo_(indirect_lo), indirect_hi_(indirect_hi) {
    double total = 0.0;
    for (std::size_t i = 0; i < terms.size(); ++i) {
        const float t = terms[i].value;
        if (!(std::isfinite(t) && t >= 0.0f)) usable_ = false;
        total += t;
        if (visible[i] == 1) lit_ += t;
        if (visible[i] != 0) not_shadowed_ += t;
    }
    usable_ = usable_ && std::isfinite(ambient) && std::isfinite(indirect_lo) && std::isfinite(indirect_hi);
    // The float bounds are fl(fl(ambient + fl(S / π)) + indirect), S a float sum in order of at most L
    // non-negative terms: |fl(S) − S| ≤ (L − 1)·u·total, and each of the three later steps adds at most
    // u·|its result| (u = 2⁻²⁴), every result at most |ambient| + total/π + |indirect|. Twice that, for the
    // double sums' own rounding and the products above, and an absolute floor for underflow.
    const double unit = 1.0 / 8388608.0;  // 2⁻²³ = 2u
    const double scale = std::abs(ambient_) + total / static_cast<double>(kPi) + std::abs(indirect_lo_) +
                         std::abs(indirect_hi_);
    slack_ = (static_cast<double>(terms.size()) + 4.0) * unit * scale + 1e-30;
}

bool DirectScreen::may_decide() const {
    if (!usable_) return true;
    const double pi = static_cast<double>(kPi);
    // The float bounds [lo, hi] hold [a, b]: a flat range's sub-ranges are flat (flat_range), so the test
    // can pass only if [a, b] is flat, or too narrow to say.
    const double a = (ambient_ + lit_ / pi) + indirect_lo_ + slack_;
    const double b = (ambient_ + not_shadowed_ / pi) + indirect_hi_ - slack_;
    if (!(a <= b)) return true;
    const float lo = float_above(a), hi = float_below(b);
    if (!(lo <= hi)) return true;
    return flat_range(rule_, lo, hi);
}

}  // namespace celbound
