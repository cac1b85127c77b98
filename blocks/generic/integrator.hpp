// integrator: x' = u, y = x.
//   inputs: u (size n); outputs: y (size n), no direct feedthrough.
//   states: x (n), initial value x0 (a number broadcasts to every element).
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Integrator final : public Block {
 public:
  struct Settings {
    Eigen::VectorXd x0;
    Given<int> size;
  };
  explicit Integrator(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  int u_;
};

}  // namespace blocksim::blocks
