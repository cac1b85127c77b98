#include "blocks/gain.hpp"

namespace blocksim::blocks {

Gain::Gain(const Params& p) : K_(p.matrix("k")) {
  scalar_ = K_.size() == 1;
  if (scalar_) {
    k_ = K_(0, 0);
    const int n = static_cast<int>(p.integer("size"));
    u_ = declare_input("u", n, "size");
    declare_output("y", n, Feedthrough::of({u_}), "size");
  } else {
    if (p.was_given("size") && p.integer("size") != K_.cols())
      Params::fail("size", "size " + std::to_string(p.integer("size")) +
                               " disagrees with the " + std::to_string(K_.cols()) +
                               " columns of k");
    u_ = declare_input("u", static_cast<int>(K_.cols()), "cols(k)");
    declare_output("y", static_cast<int>(K_.rows()), Feedthrough::of({u_}), "rows(k)");
  }
}

void Gain::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  if (scalar_) y = k_ * ctx.input(u_);
  else y.noalias() = K_ * ctx.input(u_);
}

BlockType Gain::type() {
  return make_block_type<Gain>(
      "gain", "y = k u with a scalar or matrix gain",
      {ParamSpec::matrix("k", 1.0, "gain: a number or a matrix (array of rows)"),
       ParamSpec::integer("size", 1, "signal size when k is a scalar").at_least(1).at_most(1e6)},
      BlockRole::operator_);
}

}  // namespace blocksim::blocks
