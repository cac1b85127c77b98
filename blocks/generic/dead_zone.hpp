// dead_zone: zero output inside [lower, upper], element-wise; outside it the input less the
// zone's edge: y = u - upper above it, u - lower below it, 0 between (Simulink's Dead Zone).
//   inputs: u (size `size`, or the limits' size); outputs: y, direct feedthrough.
//   One mode per element (-1 below, 0 inside, +1 above), frozen between events; the zero
//   crossings u - lower and u - upper locate the edges. y is continuous, so a row a root
//   tolerance past an edge differs from the exact value by that tolerance only.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class DeadZone final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    Eigen::VectorXd lower, upper;
    int size;
  };
  explicit DeadZone(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  Eigen::VectorXd lower_, upper_;
  int u_;
};

}  // namespace blocksim::blocks
