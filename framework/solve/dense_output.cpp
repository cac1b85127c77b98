#include "framework/solve/dense_output.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>

#include "framework/solve/serial_vector_ops.hpp"

namespace blocksim {

bool NordsieckStep::bounded_by(double limit) const {
  // |sum_j c_j zn[j]| <= sum_j |c_j| |zn[j]| <= (1 + 1e-9)^q sum_j |zn[j]| for |s| <= 1 + 1e-9,
  // and the rounding of q + 1 products and sums adds a few ulps: 1e-7 covers both.
  // One test covers a NaN (no comparison holds) and an infinity (beyond DBL_MAX).
  const double room = std::min(limit / (1.0 + 1e-7), std::numeric_limits<double>::max());
  // Sixteen elements at a time, vector by vector (Eigen's packets: GCC's -O2 does not
  // vectorise the loops).
  constexpr int kChunk = 16;
  using Chunk = Eigen::Array<double, Eigen::Dynamic, 1, 0, kChunk, 1>;
  bool ok = true;
  for (int i0 = 0; i0 < n; i0 += kChunk) {
    const int m = std::min(kChunk, n - i0);
    Chunk sum = Eigen::Map<const Eigen::ArrayXd>(zn[0] + i0, m).abs();
    for (int j = 1; j <= q; ++j) sum += Eigen::Map<const Eigen::ArrayXd>(zn[j] + i0, m).abs();
    ok &= (sum <= room).all();
  }
  return ok;
}

void nordsieck_value(double tn, double h, int q, const double* const* zn, int n, double t, double* y) {
  const double s = (t - tn) / h;
  double c[NordsieckStep::kMaxVectors];
  const double* x[NordsieckStep::kMaxVectors];
  int nvec = 0;
  for (int j = q; j >= 0; --j) {
    double cj = 1.0;
    for (int i = 0; i < j; ++i) cj *= s;
    c[nvec] = cj;
    x[nvec] = zn[j];
    ++nvec;
  }
  linear_combination(nvec, c, x, y, n);
}

}  // namespace blocksim
