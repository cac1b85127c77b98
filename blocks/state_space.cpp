#include "blocks/state_space.hpp"

namespace blocksim::blocks {

namespace {
std::string shape(const Eigen::MatrixXd& m) {
  return std::to_string(m.rows()) + "x" + std::to_string(m.cols());
}
}  // namespace

StateSpace::StateSpace(const Params& p)
    : A_(p.matrix("A")), B_(p.matrix("B")), C_(p.matrix("C")), D_(p.was_given("D") ? p.matrix("D") : Eigen::MatrixXd()) {
  const Eigen::Index n = A_.rows();
  if (A_.cols() != n) Params::fail("A", "A must be square, got " + shape(A_));
  if (B_.rows() != n)
    Params::fail("B", "B must have " + std::to_string(n) + " rows (like A), got " + shape(B_));
  if (C_.cols() != n)
    Params::fail("C", "C must have " + std::to_string(n) + " columns (like A), got " + shape(C_));
  if (!p.was_given("D")) D_ = Eigen::MatrixXd::Zero(C_.rows(), B_.cols());
  if (D_.rows() != C_.rows() || D_.cols() != B_.cols())
    Params::fail("D", "D must be " + std::to_string(C_.rows()) + "x" + std::to_string(B_.cols()) +
                          " (rows of C x columns of B), got " + shape(D_));
  Eigen::VectorXd x0 = p.vector("x0");
  if (x0.size() == 1 && n > 1) x0 = Eigen::VectorXd::Constant(n, x0[0]);
  if (x0.size() != n)
    Params::fail("x0", "x0 must have " + std::to_string(n) + " elements, got " +
                           std::to_string(x0.size()));
  has_d_ = !D_.isZero(0.0);
  u_ = declare_input("u", static_cast<int>(B_.cols()), "cols(B)");
  declare_output("y", static_cast<int>(C_.rows()), has_d_ ? Feedthrough::of({u_}) : Feedthrough::none(),
                 "rows(C)");
  declare_state(x0);
}

void StateSpace::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y.noalias() = C_ * ctx.state();
  if (has_d_) y.noalias() += D_ * ctx.input(u_);
}

void StateSpace::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  xdot.noalias() = A_ * ctx.state();
  xdot.noalias() += B_ * ctx.input(u_);
}

BlockType StateSpace::type() {
  using nlohmann::json;
  return make_block_type<StateSpace>(
      "state_space", "linear system x' = A x + B u, y = C x + D u",
      {ParamSpec::matrix("A", json::array({json::array({-1.0})}), "state matrix (n x n)"),
       ParamSpec::matrix("B", json::array({json::array({1.0})}), "input matrix (n x m)"),
       ParamSpec::matrix("C", json::array({json::array({1.0})}), "output matrix (p x n)"),
       ParamSpec::matrix("D", std::nullopt, "feedthrough matrix (p x m)").defaults_to("zeros (p x m)"),
       ParamSpec::vector("x0", 0.0, "initial state (number or vector of n)")},
      BlockRole::operator_);
}

}  // namespace blocksim::blocks
