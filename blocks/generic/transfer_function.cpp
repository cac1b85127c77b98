#include "blocks/generic/transfer_function.hpp"

namespace blocksim::blocks {

Realization realize_transfer_function(const Eigen::VectorXd& num, const Eigen::VectorXd& den) {
  if (den.size() < 2) reject(den, "must have degree 1 or more ([a0, ..., an], n >= 1; a constant ratio is a gain)");
  if (den[0] == 0.0) reject(den, "leading coefficient a0 must not be 0");
  if (num.size() == 0) reject(num, "must have at least one coefficient");
  const Eigen::Index n = den.size() - 1;
  if (num.size() > den.size())
    reject(num, "has degree " + std::to_string(num.size() - 1) + ", above the denominator's " + std::to_string(n) +
                    " (the transfer function must be proper)");
  const Eigen::VectorXd a = den / den[0];
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n + 1);
  b.tail(num.size()) = num / den[0];
  Realization r;
  r.A = Eigen::MatrixXd::Zero(n, n);
  r.A.row(0) = -a.tail(n).transpose();
  for (Eigen::Index i = 1; i < n; ++i) r.A(i, i - 1) = 1.0;
  r.B = Eigen::MatrixXd::Zero(n, 1);
  r.B(0, 0) = 1.0;
  r.C = Eigen::MatrixXd(1, n);
  for (Eigen::Index i = 0; i < n; ++i) r.C(0, i) = b[i + 1] - a[i + 1] * b[0];
  r.D = Eigen::MatrixXd::Constant(1, 1, b[0]);
  return r;
}

StateSpace::Settings TransferFunction::state_space(const Settings& s) {
  Realization r = realize_transfer_function(s.num, s.den);
  return {r.A, r.B, r.C, r.D, Eigen::VectorXd::Zero(r.A.rows())};
}

TransferFunction::TransferFunction(const Settings& s) : StateSpace(state_space(s)) {}

BlockType TransferFunction::type() {
  ParamList<Settings> p;
  p.add(&Settings::num,
        ParamSpec::vector("num", std::nullopt, "numerator [b0, ..., bm], descending powers of s").example({1.0}));
  p.add(&Settings::den,
        ParamSpec::vector("den", std::nullopt, "denominator [a0, ..., an], descending powers of s (n >= m)")
            .example({1.0, 1.0}));
  return make_block_type<TransferFunction>("transfer_function",
                                           "SISO transfer function num(s) / den(s), zero initial state", std::move(p),
                                           BlockRole::operator_);
}

}  // namespace blocksim::blocks
