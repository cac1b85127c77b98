// demux: splits u into y1, y2, ... of the sizes listed in `sizes`.
//   inputs: u (size sum(sizes)); outputs: y1 ... yN, each with direct feedthrough.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Demux final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    Eigen::VectorXd sizes;
  };
  explicit Demux(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  std::vector<int> offsets_;
  int u_ = 0;
};

}  // namespace blocksim::blocks
