// unit_delay: y_k = u_{k-1} at the hits t_k = offset + k Ts, held in between; y_0 = initial
// (framework/solve/discrete_block.hpp for the semantics).
//   inputs: u (size n); outputs: y (size n), no direct feedthrough.
//   params: sample_time Ts or [Ts, offset]; initial (y_0, number or vector); size.
#pragma once
#include "framework/solve/discrete_block.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class UnitDelay final : public DiscreteBlock {
 public:
  struct Settings {
    Eigen::VectorXd sample_time;
    Eigen::VectorXd initial;
    Given<int> size;
  };
  explicit UnitDelay(const Settings& s);
  static BlockType type();

 private:
  UnitDelay(const Settings& s, const Eigen::VectorXd& y0);
  void step(const Context& ctx, const Eigen::Ref<const Eigen::VectorXd>& xd, const Eigen::Ref<const Eigen::VectorXd>& u,
            Eigen::Ref<Eigen::VectorXd> xd_next, Eigen::Ref<Eigen::VectorXd> y) const override;
};

}  // namespace blocksim::blocks
