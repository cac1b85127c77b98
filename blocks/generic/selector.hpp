// selector: picks elements of its input by index: y[k] = u[indices[k]] (indices from 0, in
// any order, repeats allowed). inputs: u (size `size`); outputs: y (one element per index),
// direct feedthrough.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Selector final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    Eigen::VectorXd indices;
    int size;
  };
  explicit Selector(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  std::vector<int> indices_;
  int u_;
};

}  // namespace blocksim::blocks
