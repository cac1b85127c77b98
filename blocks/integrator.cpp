#include "blocks/integrator.hpp"

namespace blocksim::blocks {

Integrator::Integrator(const Params& p) {
  Eigen::VectorXd x0 = p.vector("x0");
  Eigen::Index n = p.integer("size");
  if (x0.size() > 1) {
    if (p.was_given("size") && n != x0.size())
      Params::fail("size", "size " + std::to_string(n) + " disagrees with the " +
                               std::to_string(x0.size()) + " elements of x0");
    n = x0.size();
  } else {
    x0 = Eigen::VectorXd::Constant(n, x0[0]);
  }
  u_ = declare_input("u", static_cast<int>(n), "size");
  declare_output("y", static_cast<int>(n), Feedthrough::none(), "size");
  declare_state(x0);
}

void Integrator::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y = ctx.state();
}

void Integrator::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  xdot = ctx.input(u_);
}

BlockType Integrator::type() {
  return make_block_type<Integrator>(
      "integrator", "vector integrator x' = u, y = x",
      {ParamSpec::vector("x0", 0.0, "initial state (number or vector)"),
       ParamSpec::integer("size", 1, "number of states when x0 is a number").at_least(1).at_most(1e6)},
      BlockRole::operator_);
}

}  // namespace blocksim::blocks
