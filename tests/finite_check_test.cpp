// The right-hand side's check for Inf and NaN on the bits (framework/core/finite_check.hpp)
// agrees with std::isfinite on the values where a bit trick could go wrong: the largest
// finite double, subnormals, signed zeros, infinities and NaNs of either sign and kind,
// anywhere in spans of lengths around the vector width.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "framework/core/finite_check.hpp"

namespace blocksim {
namespace {

double from_bits(std::uint64_t u) {
  double d;
  std::memcpy(&d, &u, sizeof d);
  return d;
}

TEST(FiniteCheck, AgreesWithIsfiniteOnEveryKindOfDouble) {
  using L = std::numeric_limits<double>;
  const std::vector<double> values = {0.0,
                                      -0.0,
                                      1.0,
                                      -1.0,
                                      L::denorm_min(),
                                      -L::denorm_min(),
                                      L::min(),
                                      L::max(),
                                      -L::max(),
                                      std::nextafter(L::max(), 0.0),
                                      L::infinity(),
                                      -L::infinity(),
                                      L::quiet_NaN(),
                                      -L::quiet_NaN(),
                                      L::signaling_NaN(),
                                      from_bits(0x7ff0000000000001ULL),  // smallest NaN payload
                                      from_bits(0xffffffffffffffffULL)};
  int nonfinite = 0;
  for (double v : values) {
    EXPECT_EQ(any_nonfinite(nonfinite_carry(&v, 1)), !std::isfinite(v)) << v;
    nonfinite += !std::isfinite(v);
  }
  EXPECT_EQ(nonfinite, 7);  // the list holds both kinds
  // One value among finite ones, at every place of spans of 1 to 9 values.
  for (double v : values)
    for (int n = 1; n <= 9; ++n)
      for (int at = 0; at < n; ++at) {
        std::vector<double> span(static_cast<std::size_t>(n), -L::max());
        span[static_cast<std::size_t>(at)] = v;
        EXPECT_EQ(any_nonfinite(nonfinite_carry(span.data(), n)), !std::isfinite(v))
            << v << " at " << at << " of " << n;
      }
  // Spans combine with |; an empty one is finite.
  const double inf = L::infinity(), one = 1.0;
  EXPECT_TRUE(any_nonfinite(nonfinite_carry(&one, 1) | nonfinite_carry(&inf, 1)));
  EXPECT_FALSE(any_nonfinite(nonfinite_carry(&one, 1) | nonfinite_carry(&inf, 0)));
}

}  // namespace
}  // namespace blocksim
