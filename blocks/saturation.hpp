// saturation: y = min(max(u, lower), upper), element-wise.
//   inputs: u (size `size`, or len(lower) / len(upper) when they are vectors)
//   outputs: y (same size), direct feedthrough. No states.
//   Event handling at the limits (modes) belongs to the discontinuities work; here the
//   clip is evaluated as is.
#pragma once
#include "framework/registry.hpp"

namespace blocksim::blocks {

class Saturation final : public Block {
 public:
  explicit Saturation(const Params& p);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  static BlockType type();

 private:
  Eigen::VectorXd lower_, upper_;
  int u_;
};

}  // namespace blocksim::blocks
