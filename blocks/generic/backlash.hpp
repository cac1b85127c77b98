// backlash: play of total `width` between a driver u and a driven y, element-wise. While
// u is within width / 2 of y, y holds; pushed further, y follows u width / 2 behind it
// (Simulink's Backlash). inputs: u (size `size`); outputs: y, no direct feedthrough.
//   The driven side is a state: y' = d(u - y) / time_constant, with d the dead zone of
//   half-width width / 2, so in contact y follows u - width / 2 (or u + width / 2) a lag of
//   time_constant behind and, when u turns back, it holds where it was left. A continuous
//   block cannot see du/dt, whose sign change ends an ideal contact; the lag is what lets
//   the zero crossings u - y -/+ width / 2 find it (each mode is one piece of d: -1 pushed
//   down, 0 free, +1 pushed up). A smaller time_constant is closer to the ideal and stiffer.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Backlash final : public Block {
 public:
  struct Settings {
    Eigen::VectorXd width, initial;
    double time_constant;
    int size;
  };
  explicit Backlash(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  Eigen::VectorXd half_;  // width / 2
  double tau_;
  int n_, u_;
};

}  // namespace blocksim::blocks
