// pulse: a periodic pulse train, y = amplitude during the first `duty` fraction of each
// period from t = delay on, low (default 0) otherwise (element-wise over amplitude).
//   outputs: y (size len(amplitude)), no inputs, no states.
//   Every edge (delay + k period, delay + (k + duty) period) is a time breakpoint, so the
//   integrator stops at each one exactly; at an edge the value is the one after it.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Pulse final : public Block {
 public:
  struct Settings {
    Eigen::VectorXd amplitude, low;
    double period, duty, delay;
  };
  explicit Pulse(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void time_breakpoints(double t0, double t1, std::vector<double>& out) const override;
  bool has_jacobian() const override { return true; }  // a source: every partial derivative is zero
  void calc_jacobian(const Context&, const BlockJacobian&) const override {}
  static BlockType type();
  bool high_at(double t) const;

 private:
  Eigen::VectorXd amplitude_, low_;
  double period_, duty_, delay_;
};

}  // namespace blocksim::blocks
