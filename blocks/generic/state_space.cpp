#include "blocks/generic/state_space.hpp"

namespace blocksim::blocks {

namespace {
// The nonzero entries of m, column by column: the structure of a part.
SparsityPattern nonzeros(const Eigen::MatrixXd& m) {
  SparsityPattern p;
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      if (m(r, c) != 0.0) p.emplace_back(static_cast<int>(r), static_cast<int>(c));
  return p;
}
// m's nonzero entries in the same order.
void copy_nonzeros(const Eigen::MatrixXd& m, Eigen::Map<Eigen::VectorXd> v) {
  Eigen::Index k = 0;
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      if (m(r, c) != 0.0) v[k++] = m(r, c);
}
}  // namespace

StateSpace::StateSpace(const Settings& s) : A_(s.A), B_(s.B), C_(s.C) {
  Eigen::VectorXd x0;
  std::tie(D_, x0) = checked_state_space(s);
  has_d_ = !D_.isZero(0.0);
  u_ = declare_input("u", static_cast<int>(B_.cols()), "cols(B)");
  declare_output("y", static_cast<int>(C_.rows()), has_d_ ? Feedthrough::of({u_}) : Feedthrough::none(), "rows(C)");
  declare_state(x0);
  // The matrices' zeros are structural: a chain of these has an exactly sparse Jacobian.
  declare_sparsity(JacobianPart::dxdot_dx(), nonzeros(A_));
  declare_sparsity(JacobianPart::dxdot_du(u_), nonzeros(B_));
  declare_sparsity(JacobianPart::dy_dx(0), nonzeros(C_));
  if (has_d_) declare_sparsity(JacobianPart::dy_du(0, u_), nonzeros(D_));
}

void StateSpace::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y.noalias() = C_ * ctx.state();
  if (has_d_) y.noalias() += D_ * ctx.input(u_);
}

void StateSpace::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  xdot.noalias() = A_ * ctx.state();
  xdot.noalias() += B_ * ctx.input(u_);
}

void StateSpace::calc_jacobian(const Context&, const BlockJacobian& J) const {
  copy_nonzeros(A_, J.values(JacobianPart::dxdot_dx()));
  copy_nonzeros(B_, J.values(JacobianPart::dxdot_du(u_)));
  copy_nonzeros(C_, J.values(JacobianPart::dy_dx(0)));
  if (has_d_) copy_nonzeros(D_, J.values(JacobianPart::dy_du(0, u_)));
}

BlockType StateSpace::type() {
  using nlohmann::json;
  ParamList<Settings> p;
  p.add(&Settings::A, ParamSpec::matrix("A", json::array({json::array({-1.0})}), "state matrix (n x n)"));
  p.add(&Settings::B, ParamSpec::matrix("B", json::array({json::array({1.0})}), "input matrix (n x m)"));
  p.add(&Settings::C, ParamSpec::matrix("C", json::array({json::array({1.0})}), "output matrix (p x n)"));
  p.add(&Settings::D, ParamSpec::matrix("D", std::nullopt, "feedthrough matrix (p x m)").defaults_to("zeros (p x m)"));
  p.add(&Settings::x0, ParamSpec::vector("x0", 0.0, "initial state (number or vector of n)"));
  return make_block_type<StateSpace>("state_space", "linear system x' = A x + B u, y = C x + D u", std::move(p),
                                     BlockRole::operator_);
}

}  // namespace blocksim::blocks
