// step: y = before for t < time, after for t >= time (element-wise).
//   outputs: y (size len(after)), no inputs, no states.
//   The switching time is a breakpoint: the integrator stops there exactly.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Step final : public Block {
 public:
  struct Settings {
    double time;
    Eigen::VectorXd before, after;
  };
  explicit Step(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void time_breakpoints(double t0, double t1, std::vector<double>& out) const override;
  // A source: its outputs depend on t only, every partial derivative is zero.
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context&, const BlockJacobian&) const override {}
  static BlockType type();

 private:
  double time_;
  Eigen::VectorXd before_, after_;
};

}  // namespace blocksim::blocks
