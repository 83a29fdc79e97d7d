// Float rounding made safe for bounds: directed rounding of a double to float, and the slack a float sum
// can gather, on plain numbers.
#pragma once

namespace celbound {

// The float sum of 0 + v_0 + … in order is monotone in each v_i; this adds one rounding step's worth of
// slack per remaining addition so that `partial + remaining·bound` bounds every completion from above.
double completed_sum_bound(double partial, int remaining, double bound);

// Rounds a double to the nearest float at or below / at or above it.
float float_below(double x);
float float_above(double x);

}  // namespace celbound
