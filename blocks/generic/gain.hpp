// gain: y = K u, K a scalar or a matrix.
//   inputs: u (size n = `size` for a scalar K, cols(K) for a matrix)
//   outputs: y (size n, or rows(K)), direct feedthrough from u. No states.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Gain final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    Eigen::MatrixXd k;
    Given<int> size;
  };
  explicit Gain(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  bool scalar_;
  double k_ = 1.0;
  Eigen::MatrixXd K_;
  int u_;
};

}  // namespace blocksim::blocks
