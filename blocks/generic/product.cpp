#include "blocks/generic/product.hpp"

#include "framework/core/diagnostics.hpp"

namespace blocksim::blocks {

Product::Product(const Settings& s) : ops_(s.ops) {
  if (ops_.size() < 2) reject(s.ops, ": two inputs at least (\"**\", \"*/\", ...), got \"" + ops_ + "\"");
  if (ops_[0] != '*') reject(s.ops, ": the first input is multiplied (\"*\" first), got \"" + ops_ + "\"");
  for (std::size_t k = 0; k < ops_.size(); ++k) {
    if (ops_[k] != '*' && ops_[k] != '/')
      reject(s.ops, ": each character is * or /, got \"" + std::string(1, ops_[k]) + "\" at " + std::to_string(k));
    in_.push_back(declare_input("u" + std::to_string(k + 1), s.size, "size"));
  }
  declare_output("y", s.size, Feedthrough::all(), "size");
  for (int i : in_) declare_sparsity(JacobianPart::dy_du(0, i), diagonal_pattern(s.size));
}

void Product::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y.setOnes();
  for (std::size_t k = 0; k < in_.size(); ++k) {
    const auto u = ctx.input(in_[k]);
    if (ops_[k] == '*') {
      y.array() *= u.array();
      continue;
    }
    for (Eigen::Index e = 0; e < y.size(); ++e) {
      if (u[e] == 0)
        throw SimulationError("product: division by zero: input u" + std::to_string(k + 1) + "[" + std::to_string(e) +
                              "] is 0 at t = " + fmt_number(ctx.time()));
      y[e] /= u[e];
    }
  }
}

// d y / d u_k = y / u_k for a factor, -y / u_k for a divisor (elementwise), computed
// without dividing: the product of the other factors.
void Product::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  for (std::size_t k = 0; k < in_.size(); ++k) {
    auto d = J.values(JacobianPart::dy_du(0, in_[k]));
    d.setOnes();
    for (std::size_t j = 0; j < in_.size(); ++j) {
      const auto u = ctx.input(in_[j]);
      if (j == k) {
        if (ops_[k] == '/') d.array() /= -(u.array() * u.array());
      } else {
        if (ops_[j] == '*')
          d.array() *= u.array();
        else
          d.array() /= u.array();
      }
    }
  }
}

BlockType Product::type() {
  ParamList<Settings> p;
  p.add(&Settings::ops, ParamSpec::string("ops", "**", {}, "one * or / per input, * first (\"*/\": u1 / u2)"));
  p.add(&Settings::size, ParamSpec::integer("size", 1, "size of every input and of y").at_least(1).at_most(1e6));
  return make_block_type<Product>("product", "element-wise product and quotient of its inputs", std::move(p));
}

}  // namespace blocksim::blocks
