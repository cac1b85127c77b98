// pid: the parallel PID controller with a filtered derivative, element-wise:
//   u = Kp e + Ki I + Kd N (e - w),   I' = e,   w' = N (e - w)
// (the derivative term is Kd N s / (s + N) e), then limited to [lower, upper]. Anti-windup
// by clamping: while the output is at a limit and e pushes it further, I stops.
//   inputs: e (size `size`); outputs: u (same size), direct feedthrough.
//   states: I, w (size each). With limits, one mode per element (below / inside / above,
//   as saturation's) and zero crossings u_raw - lower, u_raw - upper.
#pragma once
#include <optional>

#include "framework/core/param_list.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Pid final : public Block {
 public:
  struct Settings {
    double Kp, Ki, Kd, N;
    std::optional<double> lower, upper;
    Eigen::VectorXd initial_integral;
    Given<int> size;
  };
  explicit Pid(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  double raw(const Context& ctx, Eigen::Index i) const;
  double kp_, ki_, kd_, n_, lower_, upper_;
  bool limited_;
  int size_, e_;
};

}  // namespace blocksim::blocks
