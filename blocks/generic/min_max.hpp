// min_max: the smallest or largest of its inputs (`function`: min | max).
//   With `inputs` >= 2: inputs u1 ... un (size `size` each), y element-wise over them.
//   With `inputs` = 1: input u (size `size`), y (size 1) over u's elements.
//   Direct feedthrough. One mode per output element: which candidate it takes, frozen between
//   events, so y is smooth while the solver steps; for each other candidate a zero crossing
//   (the chosen one less it, for max) locates where that candidate overtakes.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class MinMax final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    std::string function;
    int inputs, size;
  };
  explicit MinMax(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  // Candidate j of output element i.
  double candidate(const Context& ctx, int i, int j) const {
    return reduce_ ? ctx.input(in_[0])[j] : ctx.input(in_[static_cast<std::size_t>(j)])[i];
  }
  // > 0 when a is the better choice than b (larger for max, smaller for min).
  double lead(double a, double b) const { return max_ ? a - b : b - a; }
  bool max_, reduce_;
  int outputs_, candidates_;  // output elements, candidates per element
  std::vector<int> in_;
};

}  // namespace blocksim::blocks
