#include "bounds/float_rounding.hpp"

#include <cmath>
#include <limits>

namespace celbound {

float float_below(double x) {
    const auto f = static_cast<float>(x);
    return static_cast<double>(f) > x ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
}

float float_above(double x) {
    const auto f = static_cast<float>(x);
    return static_cast<double>(f) < x ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}

double completed_sum_bound(double partial, int remaining, double bound) {
    if (remaining <= 0) return partial;
    constexpr double unit = 1.0 / 8388608.0;  // 2^-23: twice float's unit roundoff
    return (partial + static_cast<double>(remaining) * bound) * (1.0 + static_cast<double>(remaining + 1) * unit);
}

}  // namespace celbound
