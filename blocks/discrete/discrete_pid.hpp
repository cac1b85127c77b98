// discrete_pid: the parallel PID controller at the hits t_k = offset + k Ts, element-wise:
//   f_k = (f_(k-1) + Ts N e_k) / (1 + Ts N)           derivative filter (backward Euler)
//   u_k = clamp(Kp e_k + Ki I_k + Kd N (e_k - f_k), lower, upper)
//   I_(k+1) = I_k + Ts e_k                            integral (forward Euler)
// Anti-windup by clamping: while u is at a limit and e_k pushes it further, I stops. u is
// held between hits (framework/solve/discrete_block.hpp).
//   inputs: e (size `size`); outputs: u (same size). Discrete state: I, f.
#pragma once
#include <optional>

#include "framework/solve/discrete_block.hpp"
#include "framework/core/param_list.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class DiscretePid final : public DiscreteBlock {
 public:
  struct Settings {
    double Kp, Ki, Kd, N;
    std::optional<double> lower, upper;
    Eigen::VectorXd initial_integral;
    Given<int> size;
    Eigen::VectorXd sample_time;
  };
  explicit DiscretePid(const Settings& s);
  static BlockType type();

 private:
  DiscretePid(const Settings& s, const Eigen::VectorXd& i0);
  void step(const Context& ctx, const Eigen::Ref<const Eigen::VectorXd>& xd, const Eigen::Ref<const Eigen::VectorXd>& e,
            Eigen::Ref<Eigen::VectorXd> xd_next, Eigen::Ref<Eigen::VectorXd> u) const override;
  double kp_, ki_, kd_, n_, lower_, upper_;
  int size_;
};

}  // namespace blocksim::blocks
