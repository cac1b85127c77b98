#include "blocks/saturation.hpp"

namespace blocksim::blocks {

Saturation::Saturation(const Params& p) : lower_(p.vector("lower")), upper_(p.vector("upper")) {
  Eigen::Index n = p.integer("size");
  if (lower_.size() > 1) n = lower_.size();
  if (upper_.size() > 1) {
    if (lower_.size() > 1 && upper_.size() != lower_.size())
      Params::fail("upper", "upper has " + std::to_string(upper_.size()) + " elements, lower has " +
                                std::to_string(lower_.size()));
    n = upper_.size();
  }
  if (lower_.size() == 1) lower_ = Eigen::VectorXd::Constant(n, lower_[0]);
  if (upper_.size() == 1) upper_ = Eigen::VectorXd::Constant(n, upper_[0]);
  for (Eigen::Index i = 0; i < n; ++i)
    if (!(lower_[i] <= upper_[i]))
      Params::fail("upper", "upper[" + std::to_string(i) + "] = " + fmt_number(upper_[i]) +
                                " is below lower[" + std::to_string(i) + "] = " + fmt_number(lower_[i]));
  u_ = declare_input("u", static_cast<int>(n), "size");
  declare_output("y", static_cast<int>(n), {u_}, "size");
}

void Saturation::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y = ctx.input(u_).cwiseMax(lower_).cwiseMin(upper_);
}

BlockType Saturation::type() {
  return make_block_type<Saturation>(
      "saturation", "element-wise limits: y = min(max(u, lower), upper)",
      {ParamSpec::vector("lower", -1.0, "lower limit (number or vector)"),
       ParamSpec::vector("upper", 1.0, "upper limit (number or vector)"),
       ParamSpec::integer("size", 1, "signal size when both limits are numbers").at_least(1).at_most(1e6)});
}

}  // namespace blocksim::blocks
