// piecewise_constant: a signal that is constant on time intervals.
//   outputs: y (size len(initial)); no inputs, no states.
//   y = initial for t < times[0], values[k] for times[k] <= t < times[k+1].
//   Every switching time is a breakpoint: the integrator stops and restarts there.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class PiecewiseConstant final : public Block {
 public:
  struct Settings {
    Eigen::VectorXd times;
    Eigen::MatrixXd values;
    Eigen::VectorXd initial;
  };
  explicit PiecewiseConstant(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void time_breakpoints(double t0, double t1, std::vector<double>& out) const override;
  // A source: its outputs depend on t only, every partial derivative is zero.
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context&, const BlockJacobian&) const override {}
  static BlockType type();

 private:
  std::vector<double> times_;
  Eigen::VectorXd initial_;
  Eigen::MatrixXd values_;  // one row per interval
};

}  // namespace blocksim::blocks
