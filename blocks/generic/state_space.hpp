// state_space: x' = A x + B u, y = C x + D u.
//   inputs: u (size cols(B)); outputs: y (size rows(C)), direct feedthrough only when D != 0.
//   states: x (size rows(A)), initial value x0.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

// Checks that the settings' A (n x n), B (n x m), C (p x n), D (p x m, zeros when absent)
// and x0 (n, or a number) agree, rejecting the first that does not at its parameter;
// returns D and x0 as used. For state_space and discrete_state_space.
template <class Settings>
std::pair<Eigen::MatrixXd, Eigen::VectorXd> checked_state_space(const Settings& s) {
  auto shape = [](const Eigen::MatrixXd& m) { return std::to_string(m.rows()) + "x" + std::to_string(m.cols()); };
  const Eigen::MatrixXd D = s.D.value_or(Eigen::MatrixXd::Zero(s.C.rows(), s.B.cols()));
  const Eigen::Index n = s.A.rows();
  if (s.A.cols() != n) reject(s.A, "must be square, got " + shape(s.A));
  if (s.B.rows() != n) reject(s.B, "must have " + std::to_string(n) + " rows (like A), got " + shape(s.B));
  if (s.C.cols() != n) reject(s.C, "must have " + std::to_string(n) + " columns (like A), got " + shape(s.C));
  if (D.rows() != s.C.rows() || D.cols() != s.B.cols())
    reject(s.D, "must be " + std::to_string(s.C.rows()) + "x" + std::to_string(s.B.cols()) +
                    " (rows of C x columns of B), got " + shape(D));
  Eigen::VectorXd x0 = s.x0;
  if (x0.size() == 1 && n > 1) x0 = Eigen::VectorXd::Constant(n, x0[0]);
  if (x0.size() != n) reject(s.x0, "must have " + std::to_string(n) + " elements, got " + std::to_string(x0.size()));
  return {D, x0};
}

class StateSpace : public Block {
 public:
  struct Settings {
    Eigen::MatrixXd A, B, C;
    std::optional<Eigen::MatrixXd> D;
    Eigen::VectorXd x0;
  };
  explicit StateSpace(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  Eigen::MatrixXd A_, B_, C_, D_;
  bool has_d_;
  int u_;
};

}  // namespace blocksim::blocks
