// The output grid t_k = t0 + k*h, with each time the double nearest to the decimal value.
//
// Computed naively, 39 * 0.1 is 3.9000000000000004, and a CSV that says so confuses
// every reader. When t0 and h are short decimals (as written in a diagram: 0, 1e-4, 0.5),
// t_k is computed as an exact integer count of the decimal step divided (or multiplied) by
// an exact power of ten, so the result is the correctly rounded t0 + k*h: row 39 of a
// 0.1 s grid is 3.9. Other steps fall back to t0 + k*h.
#pragma once

#include <cstdint>

namespace blocksim {

class OutputGrid {
 public:
  OutputGrid(double t0, double h);
  double at(long k) const;
  bool decimal() const { return decimal_; }  // exact decimal arithmetic in use

 private:
  double t0_, h_;
  bool decimal_ = false;
  // t_k = (a + k*b) / scale (scale_divides) or (a + k*b) * scale, a and b integers.
  double a_ = 0, b_ = 0, scale_ = 1;
  bool scale_divides_ = true;
  double k_max_ = 0;  // beyond this k the integers are no longer exact
};

}  // namespace blocksim
