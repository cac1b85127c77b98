// product: y = u1 op2 u2 op3 u3 ..., element-wise, each op * or / (`ops`, one character
// per input, the first * : "**" multiplies two inputs, "*/" divides the first by the
// second). inputs: u1 ... un (size `size` each); outputs: y, direct feedthrough.
//   A division by an element that is exactly zero ends the run, naming the input, the
//   element and the time.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Product final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    std::string ops;
    int size;
  };
  explicit Product(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  std::string ops_;
  std::vector<int> in_;
};

}  // namespace blocksim::blocks
