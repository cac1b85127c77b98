// sign: y = sign(u), element-wise (-1, 0 or +1). inputs: u (size `size`); outputs: y, direct
//   feedthrough. One mode per element, the sign taken, frozen between events; the zero
//   crossing u locates each change. Mode 0 (u exactly 0 at the last event) outputs sign(u),
//   so a signal leaving zero without a located crossing still reads right.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Sign final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    int size;
  };
  explicit Sign(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }  // dy/du = 0: piecewise constant
  void calc_jacobian(const Context&, const BlockJacobian&) const override {}
  static BlockType type();

 private:
  int u_;
};

}  // namespace blocksim::blocks
