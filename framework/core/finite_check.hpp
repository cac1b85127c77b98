// Is any of these doubles Inf or NaN? On the bits, for the right-hand side's check of
// every value it wrote (RunContext::derivatives_and_check).
//
// A double is Inf or NaN exactly when its exponent field is all ones; adding one to that
// field then, and only then, carries into the sign bit. Integer and, add and or
// vectorize (two values per SSE2 instruction) where a loop of std::isfinite does not.
#pragma once

#include <cstdint>
#include <cstring>

namespace blocksim {

// Bit 63 of the result is set when some p[i] (i < n) is Inf or NaN; results of several
// spans combine with |.
inline std::uint64_t nonfinite_carry(const double* p, int n) {
  constexpr std::uint64_t kExponent = 0x7ff0000000000000ULL, kExponentOne = 0x0010000000000000ULL;
  std::uint64_t carry = 0;
  for (int i = 0; i < n; ++i) {
    std::uint64_t u;
    std::memcpy(&u, p + i, sizeof u);
    carry |= (u & kExponent) + kExponentOne;
  }
  return carry;
}

inline bool any_nonfinite(std::uint64_t carry) { return (carry >> 63) != 0; }

}  // namespace blocksim
