// clock: y = t, the simulation time. outputs: y (1), no inputs, no states.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Clock final : public Block {
 public:
  Clock() { declare_output("y", 1, Feedthrough::none()); }
  void calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override { y[0] = ctx.time(); }
  bool has_jacobian() const override { return true; }  // depends on t only
  void calc_jacobian(const Context&, const BlockJacobian&) const override {}
  static BlockType type() { return make_block_type<Clock>("clock", "the simulation time, y = t", BlockRole::source); }
};

}  // namespace blocksim::blocks
