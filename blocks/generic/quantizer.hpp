// quantizer: y = q round(u / q), element-wise (round half away from zero).
//   inputs: u (size `size`); outputs: y (same size), direct feedthrough. No states.
//   With zero_crossings (default): the level of each element is a mode, frozen between
//   events, and the zero crossings u - (level -+ 1/2) q locate the level changes, so the
//   integrator never steps across a jump. Without: rounded at every call (right after a
//   hold or a sampled block, whose outputs do not change between hits).
#pragma once
#include "framework/core/param_list.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Quantizer final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    double interval;
    Given<int> size;
    bool zero_crossings;
  };
  explicit Quantizer(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context&, const BlockJacobian&) const override {}  // dy/du = 0 between jumps
  static BlockType type();

 private:
  int level_of(double u) const;
  double q_;
  bool events_;
  int u_;
};

}  // namespace blocksim::blocks
