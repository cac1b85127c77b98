// relay: an on/off switch with hysteresis, element-wise: it turns on when u rises to `on`
// and off when u falls to `off` (off <= on), and holds between them.
//   inputs: u (size `size`); outputs: y = on_value or off_value, direct feedthrough.
//   One mode per element (1 on, 0 off), frozen between events; the zero crossings u - on
//   (rising) and u - off (falling) locate the switches. At the start an element is on when
//   u >= on, off when u <= off, and `initial` ("off" or "on") between them.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Relay final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    double on, off;
    Eigen::VectorXd on_value, off_value;
    int size;
    std::string initial;
  };
  explicit Relay(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }  // dy/du = 0: piecewise constant
  void calc_jacobian(const Context&, const BlockJacobian&) const override {}
  static BlockType type();

 private:
  double on_, off_;
  Eigen::VectorXd on_value_, off_value_;
  bool initially_on_;
  int u_;
};

}  // namespace blocksim::blocks
