// discrete_state_space: at the hits t_k = offset + k Ts,
//   y_k = C x_k + D u_k,   x_(k+1) = A x_k + B u_k,
// y held until the next hit (framework/solve/discrete_block.hpp for the semantics).
//   inputs: u (size cols(B)); outputs: y (size rows(C)), held: no feedthrough between hits.
//   params: A, B, C, D (zeros when absent), x0, sample_time Ts or [Ts, offset].
#pragma once
#include <optional>

#include "framework/solve/discrete_block.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class DiscreteStateSpace : public DiscreteBlock {
 public:
  struct Settings {
    Eigen::MatrixXd A, B, C;
    std::optional<Eigen::MatrixXd> D;
    Eigen::VectorXd x0;
    Eigen::VectorXd sample_time;
  };
  explicit DiscreteStateSpace(const Settings& s);
  static BlockType type();

 private:
  DiscreteStateSpace(const Settings& s, const std::pair<Eigen::MatrixXd, Eigen::VectorXd>& d_x0);
  void step(const Context& ctx, const Eigen::Ref<const Eigen::VectorXd>& xd, const Eigen::Ref<const Eigen::VectorXd>& u,
            Eigen::Ref<Eigen::VectorXd> xd_next, Eigen::Ref<Eigen::VectorXd> y) const override;
  Eigen::MatrixXd A_, B_, C_, D_;
};

}  // namespace blocksim::blocks
