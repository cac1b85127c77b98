#include "framework/solve/output_grid.hpp"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <string>

namespace blocksim {

namespace {

// v as mantissa * 10^exponent with the digits of its shortest round-trip representation.
bool to_decimal(double v, std::int64_t& mantissa, int& exponent) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific);
  if (res.ec != std::errc()) return false;
  const std::string s(buf, res.ptr);  // "-1.2345e-04"
  const auto e = s.find('e');
  if (e == std::string::npos) return false;
  std::int64_t m = 0;
  int digits_after_point = 0;
  bool after_point = false, negative = false;
  for (std::size_t i = 0; i < e; ++i) {
    const char c = s[i];
    if (c == '-')
      negative = true;
    else if (c == '.')
      after_point = true;
    else {
      m = m * 10 + (c - '0');
      if (after_point) ++digits_after_point;
    }
  }
  mantissa = negative ? -m : m;
  exponent = std::atoi(s.c_str() + e + 1) - digits_after_point;
  return true;
}

double pow10(int n) {
  double p = 1;
  for (int i = 0; i < n; ++i) p *= 10;  // exact up to 10^22
  return p;
}

}  // namespace

OutputGrid::OutputGrid(double t0, double h) : t0_(t0), h_(h) {
  std::int64_t mt = 0, mh = 0;
  int et = 0, eh = 0;
  if (!std::isfinite(t0) || !std::isfinite(h) || !(h > 0)) return;
  if (!to_decimal(t0, mt, et) || !to_decimal(h, mh, eh)) return;
  // Only short decimals (what a person types): 0.3333333333333333 is a third, not a decimal.
  if (std::llabs(mt) >= 1'000'000'000'000 || mh >= 1'000'000'000'000) return;
  if (mt == 0) et = eh;
  const int e = std::min(et, eh);
  if (e < -22 || e > 22) return;
  // Bring both to the common exponent e; the integers must stay exact (< 2^53).
  const double limit = 9007199254740992.0;  // 2^53
  const double a = static_cast<double>(mt) * pow10(et - e);
  const double b = static_cast<double>(mh) * pow10(eh - e);
  if (std::abs(a) >= limit || b >= limit || et - e > 22 || eh - e > 22) return;
  a_ = a;
  b_ = b;
  scale_divides_ = e < 0;
  scale_ = pow10(e < 0 ? -e : e);
  k_max_ = std::floor((limit - std::abs(a)) / b);
  decimal_ = true;
}

double OutputGrid::at(long k) const {
  const double kd = static_cast<double>(k);
  if (!decimal_ || kd > k_max_) return t0_ + kd * h_;
  const double n = a_ + kd * b_;  // exact
  return scale_divides_ ? n / scale_ : n * scale_;
}

}  // namespace blocksim
