#include "blocks/generic/interpolation.hpp"

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>

#include <cmath>

namespace blocksim::blocks {

namespace {

int sign(double v) { return (v > 0) - (v < 0); }

}  // namespace

std::vector<double> pchip_slopes(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  const auto n = static_cast<std::size_t>(x.size());
  std::vector<double> h(n - 1), delta(n - 1), d(n, 0.0);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    h[k] = x[static_cast<Eigen::Index>(k + 1)] - x[static_cast<Eigen::Index>(k)];
    delta[k] = (y[static_cast<Eigen::Index>(k + 1)] - y[static_cast<Eigen::Index>(k)]) / h[k];
  }
  if (n == 2) return {delta[0], delta[0]};
  for (std::size_t k = 1; k + 1 < n; ++k) {
    if (sign(delta[k - 1]) * sign(delta[k]) <= 0) continue;  // an extremum or a flat part: 0
    const double w1 = 2 * h[k] + h[k - 1], w2 = h[k] + 2 * h[k - 1];
    d[k] = (w1 + w2) / (w1 / delta[k - 1] + w2 / delta[k]);
  }
  auto edge = [](double h0, double h1, double m0, double m1) {
    double e = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1);
    if (sign(e) != sign(m0))
      e = 0;
    else if (sign(m0) != sign(m1) && std::abs(e) > 3 * std::abs(m0))
      e = 3 * m0;
    return e;
  };
  d[0] = edge(h[0], h[1], delta[0], delta[1]);
  d[n - 1] = edge(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
  return d;
}

// The derivatives at the breakpoints of the not-a-knot cubic spline (scipy's CubicSpline
// default, MATLAB's spline): continuous second derivatives, and a continuous third one at
// the second and the second-last breakpoints. A tridiagonal system; two points give the
// line, three the parabola through them (as scipy does).
std::vector<double> spline_slopes(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  const Eigen::Index n = x.size();
  Eigen::VectorXd h(n - 1), delta(n - 1);
  for (Eigen::Index k = 0; k + 1 < n; ++k) {
    h[k] = x[k + 1] - x[k];
    delta[k] = (y[k + 1] - y[k]) / h[k];
  }
  if (n == 2) return {delta[0], delta[0]};
  std::vector<Eigen::Triplet<double>> a;  // the tridiagonal matrix
  Eigen::VectorXd b(n);
  for (Eigen::Index k = 1; k + 1 < n; ++k) {
    a.emplace_back(k, k - 1, h[k]);
    a.emplace_back(k, k, 2 * (h[k - 1] + h[k]));
    a.emplace_back(k, k + 1, h[k - 1]);
    b[k] = 3 * (h[k] * delta[k - 1] + h[k - 1] * delta[k]);
  }
  if (n == 3) {  // the parabola: equal second derivatives at the two ends
    a.emplace_back(0, 0, 1.0);
    a.emplace_back(0, 1, 1.0);
    a.emplace_back(2, 1, 1.0);
    a.emplace_back(2, 2, 1.0);
    b[0] = 2 * delta[0];
    b[2] = 2 * delta[1];
  } else {
    const double d0 = x[2] - x[0], d1 = x[n - 1] - x[n - 3];
    a.emplace_back(0, 0, h[1]);
    a.emplace_back(0, 1, d0);
    b[0] = ((h[0] + 2 * d0) * h[1] * delta[0] + h[0] * h[0] * delta[1]) / d0;
    a.emplace_back(n - 1, n - 2, d1);
    a.emplace_back(n - 1, n - 1, h[n - 3]);
    b[n - 1] = (h[n - 2] * h[n - 2] * delta[n - 3] + (2 * d1 + h[n - 2]) * h[n - 3] * delta[n - 2]) / d1;
  }
  Eigen::SparseMatrix<double> m(n, n);
  m.setFromTriplets(a.begin(), a.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(m);
  const Eigen::VectorXd slopes = lu.solve(b);
  return {slopes.data(), slopes.data() + n};
}

}  // namespace blocksim::blocks
