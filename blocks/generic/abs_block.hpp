// abs: y = |u|, element-wise. inputs: u (size `size`); outputs: y, direct feedthrough.
//   One mode per element, the sign taken (+1 or -1), frozen between events, so y is
//   smooth while the solver steps; the zero crossing u locates each change of sign.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Abs final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    int size;
  };
  explicit Abs(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  int u_;
};

}  // namespace blocksim::blocks
