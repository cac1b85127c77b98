// state_space: x' = A x + B u, y = C x + D u.
//   inputs: u (size cols(B)); outputs: y (size rows(C)), direct feedthrough only when D != 0.
//   states: x (size rows(A)), initial value x0.
#pragma once
#include "framework/registry.hpp"

namespace blocksim::blocks {

class StateSpace final : public Block {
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
