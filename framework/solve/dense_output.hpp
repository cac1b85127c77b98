// Dense output away from the integrator: the polynomial of a step, copied out, and its
// value at a time inside the step.
//
// CVODE keeps the solution of its last step as a Nordsieck history array: on
// [tn - h, tn] the solution is the polynomial
//     y(t) = sum_{j=0..q} zn[j] s^j,   s = (t - tn) / h,
// and CVodeGetDky evaluates it. A run that logs its rows on a writer thread hands the
// writer a copy of each step's array (one copy however many rows fall in the step) with the
// rows' times; the writer evaluates the polynomial there (nordsieck_value), which is what the
// solver's thread did for every row. The value is the integrator's own to the bit: the same
// coefficients, computed as CVodeGetDky computes them, and the same sums (serial_vector_ops).
#pragma once

namespace blocksim {

struct NordsieckStep {
  static constexpr int kMaxVectors = 13;  // q + 1 for Adams' highest order, 12
  long serial = -1;                       // another value after every step
  double tn = 0, h = 0;                   // the step ended at tn and was h long
  int q = 0;                              // the polynomial's degree, the step's order
  int n = 0;                              // values per vector
  const double* zn[kMaxVectors] = {};     // zn[0..q]

  // s of a time in the step (CVodeGetDky's expression).
  double s(double t) const { return (t - tn) / h; }
  // Whether every value of the polynomial on the step, and a little beyond (|s| <= 1 + 1e-9),
  // is finite and within [-limit, limit]: then no row interpolated in the step can be
  // beyond the limit (the bound is sum_j |zn[j]|, with room for the sums' rounding).
  bool bounded_by(double limit) const;
};

// y[0..n) = the polynomial at t: CVodeGetDky(t, 0)'s coefficients s^j, computed as it
// does (a product, left to right), combined in its order (zn[q] first).
void nordsieck_value(double tn, double h, int q, const double* const* zn, int n, double t, double* y);
inline void nordsieck_value(const NordsieckStep& p, double t, double* y) {
  nordsieck_value(p.tn, p.h, p.q, p.zn, p.n, t, y);
}

}  // namespace blocksim
