// sum: y = sum_i s_i u_i with signs s_i = +1 or -1 from the string `signs` ("+-+").
//   inputs: u1 ... uN (N = len(signs), each of size `size`)
//   outputs: y (size `size`), direct feedthrough from every input. No states.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Sum final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    std::string signs;
    int size;
  };
  explicit Sum(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  std::vector<double> signs_;
};

}  // namespace blocksim::blocks
