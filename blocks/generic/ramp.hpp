// ramp: y = offset for t < start, offset + slope (t - start) from then on (element-wise).
//   outputs: y (size len(slope)), no inputs, no states. The start is a time breakpoint.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Ramp final : public Block {
 public:
  struct Settings {
    Eigen::VectorXd slope, offset;
    double start;
  };
  explicit Ramp(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void time_breakpoints(double t0, double t1, std::vector<double>& out) const override;
  bool has_jacobian() const override { return true; }  // a source: every partial derivative is zero
  void calc_jacobian(const Context&, const BlockJacobian&) const override {}
  static BlockType type();

 private:
  Eigen::VectorXd slope_, offset_;
  double start_;
};

}  // namespace blocksim::blocks
