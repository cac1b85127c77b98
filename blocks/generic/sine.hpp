// sine: y = amplitude * sin(omega t + phase) + bias (element-wise).
//   outputs: y (size len(amplitude)), no inputs, no states.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Sine final : public Block {
 public:
  struct Settings {
    Eigen::VectorXd amplitude, omega, phase, bias;
  };
  explicit Sine(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  // A source: its outputs depend on t only, every partial derivative is zero.
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context&, const BlockJacobian&) const override {}
  static BlockType type();

 private:
  Eigen::VectorXd amplitude_, omega_, phase_, bias_;
};

}  // namespace blocksim::blocks
