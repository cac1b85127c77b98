// constant: y = value.
//   outputs: y (size len(value)), no inputs, no states.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Constant final : public Block {
 public:
  Timing timing() const override { return Timing::constant; }
  struct Settings {
    Eigen::VectorXd value;
  };
  explicit Constant(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  // A source: its outputs depend on t only, every partial derivative is zero.
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context&, const BlockJacobian&) const override {}
  static BlockType type();

 private:
  Eigen::VectorXd value_;
};

}  // namespace blocksim::blocks
