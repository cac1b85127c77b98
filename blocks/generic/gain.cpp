#include "blocks/generic/gain.hpp"

namespace blocksim::blocks {

Gain::Gain(const Settings& s) : K_(s.k) {
  scalar_ = K_.size() == 1;
  if (scalar_) {
    k_ = K_(0, 0);
    const int n = s.size;
    u_ = declare_input("u", n, "size");
    declare_output("y", n, Feedthrough::of({u_}), "size");
    declare_sparsity(JacobianPart::dy_du(0, u_), diagonal_pattern(n));
  } else {
    if (s.size.given && s.size.value != K_.cols())
      reject(s.size,
             std::to_string(s.size.value) + " disagrees with the " + std::to_string(K_.cols()) + " columns of k");
    u_ = declare_input("u", static_cast<int>(K_.cols()), "cols(k)");
    declare_output("y", static_cast<int>(K_.rows()), Feedthrough::of({u_}), "rows(k)");
  }
}

void Gain::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  if (scalar_)
    y = k_ * ctx.input(u_);
  else
    y.noalias() = K_ * ctx.input(u_);
}

void Gain::calc_jacobian(const Context&, const BlockJacobian& J) const {
  if (scalar_)
    J.values(JacobianPart::dy_du(0, u_)).setConstant(k_);
  else
    J.dy_du(0, u_) = K_;
}

BlockType Gain::type() {
  ParamList<Settings> p;
  p.add(&Settings::k, ParamSpec::matrix("k", 1.0, "gain: a number or a matrix (array of rows)"));
  p.add(&Settings::size, ParamSpec::integer("size", 1, "signal size when k is a scalar").at_least(1).at_most(1e6));
  return make_block_type<Gain>("gain", "y = k u with a scalar or matrix gain", std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
