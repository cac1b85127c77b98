// mux: y = [u1; u2; ...], inputs of the sizes listed in `sizes`.
//   inputs: u1 ... uN; outputs: y (size sum(sizes)), direct feedthrough. No states.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Mux final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    Eigen::VectorXd sizes;
  };
  explicit Mux(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  std::vector<int> sizes_;
};

}  // namespace blocksim::blocks
