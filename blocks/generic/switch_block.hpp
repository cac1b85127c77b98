// switch: y = u1 while the control input is >= threshold, else u2 (element-wise data, a
// scalar control). inputs: u1, control (1), u2; outputs: y, direct feedthrough.
//   One mode (1: u1 passes, 0: u2), frozen between events; the zero crossing
//   control - threshold locates the switches.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Switch final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    double threshold;
    int size;
  };
  explicit Switch(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  double threshold_;
  int u1_, control_, u2_;
};

}  // namespace blocksim::blocks
