// discrete_transfer_function: y = (b0 z^m + ... + bm) / (a0 z^n + ... + an) u at the hits
// t_k = offset + k Ts (descending powers of z, as Simulink's Discrete Transfer Fcn),
// realized in controllable canonical form with zero initial state; y held between hits.
//   inputs: u (size 1); outputs: y (size 1).
//   params: num, den (a0 != 0, n >= 1, m <= n), sample_time Ts or [Ts, offset].
#pragma once
#include "blocks/discrete/discrete_state_space.hpp"

namespace blocksim::blocks {

class DiscreteTransferFunction final : public DiscreteStateSpace {
 public:
  struct Settings {
    Eigen::VectorXd num, den;
    Eigen::VectorXd sample_time;
  };
  explicit DiscreteTransferFunction(const Settings& s);
  static BlockType type();

 private:
  static DiscreteStateSpace::Settings state_space(const Settings& s);
};

}  // namespace blocksim::blocks
