#include "blocks/generic/integrator.hpp"

namespace blocksim::blocks {

Integrator::Integrator(const Settings& s) {
  Eigen::VectorXd x0 = s.x0;
  Eigen::Index n = s.size;
  if (x0.size() > 1) {
    if (s.size.given && n != x0.size())
      reject(s.size, std::to_string(n) + " disagrees with the " + std::to_string(x0.size()) + " elements of x0");
    n = x0.size();
  } else {
    x0 = Eigen::VectorXd::Constant(n, x0[0]);
  }
  u_ = declare_input("u", static_cast<int>(n), "size");
  declare_output("y", static_cast<int>(n), Feedthrough::none(), "size");
  declare_state(x0);
  declare_sparsity(JacobianPart::dxdot_dx(), {});
  declare_sparsity(JacobianPart::dxdot_du(u_), diagonal_pattern(static_cast<int>(n)));
  declare_sparsity(JacobianPart::dy_dx(0), diagonal_pattern(static_cast<int>(n)));
}

void Integrator::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { y = ctx.state(); }

void Integrator::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const { xdot = ctx.input(u_); }

void Integrator::calc_jacobian(const Context&, const BlockJacobian& J) const {
  J.values(JacobianPart::dxdot_du(u_)).setOnes();
  J.values(JacobianPart::dy_dx(0)).setOnes();
}

BlockType Integrator::type() {
  ParamList<Settings> p;
  p.add(&Settings::x0, ParamSpec::vector("x0", 0.0, "initial state (number or vector)"));
  p.add(&Settings::size,
        ParamSpec::integer("size", 1, "number of states when x0 is a number").at_least(1).at_most(1e6));
  return make_block_type<Integrator>("integrator", "vector integrator x' = u, y = x", std::move(p),
                                     BlockRole::operator_);
}

}  // namespace blocksim::blocks
