// saturation: y = min(max(u, lower), upper), element-wise.
//   inputs: u (size `size`, or len(lower) / len(upper) when they are vectors)
//   outputs: y (same size), direct feedthrough. No states.
//   With zero_crossings (default): one mode per element, below (-1) / inside (0) /
//   above (+1) the limits, frozen between events, so y is smooth while the integrator
//   steps; zero crossings u - lower and u - upper locate the entry and exit times.
//   Without: the clip is evaluated as is at every call.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Saturation final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    Eigen::VectorXd lower, upper;
    int size;
    bool zero_crossings;
    nlohmann::json effort_limits_of;
  };
  explicit Saturation(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  Eigen::VectorXd lower_, upper_;
  bool events_;
  int u_;
};

}  // namespace blocksim::blocks
