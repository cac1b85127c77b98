// zero_order_hold: samples u at the hits t_k = offset + k Ts and holds it: y(t) = u(t_k)
// for t_k <= t < t_{k+1} (framework/solve/discrete_block.hpp for the semantics).
//   inputs: u (size n); outputs: y (size n), no direct feedthrough between hits.
//   params: sample_time Ts or [Ts, offset]; initial (y before the first hit); size.
#pragma once
#include "framework/solve/discrete_block.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class ZeroOrderHold final : public DiscreteBlock {
 public:
  struct Settings {
    Eigen::VectorXd sample_time;
    Eigen::VectorXd initial;
    Given<int> size;
  };
  explicit ZeroOrderHold(const Settings& s);
  bool is_rate_transition() const override { return true; }
  static BlockType type();

 private:
  ZeroOrderHold(const Settings& s, const Eigen::VectorXd& y0);
  void step(const Context& ctx, const Eigen::Ref<const Eigen::VectorXd>& xd, const Eigen::Ref<const Eigen::VectorXd>& u,
            Eigen::Ref<Eigen::VectorXd> xd_next, Eigen::Ref<Eigen::VectorXd> y) const override;
};

}  // namespace blocksim::blocks
