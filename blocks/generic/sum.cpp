#include "blocks/generic/sum.hpp"

namespace blocksim::blocks {

Sum::Sum(const Settings& s) {
  if (s.signs.empty() || s.signs.size() > 64) reject(s.signs, "must have 1 to 64 characters");
  for (char c : s.signs) {
    if (c != '+' && c != '-') reject(s.signs, "may only contain '+' and '-', got \"" + s.signs + "\"");
    signs_.push_back(c == '+' ? 1.0 : -1.0);
  }
  const int n = s.size;
  for (std::size_t i = 0; i < signs_.size(); ++i) declare_input("u" + std::to_string(i + 1), n, "size");
  declare_output("y", n, "size");
  for (int i = 0; i < num_inputs(); ++i) declare_sparsity(JacobianPart::dy_du(0, i), diagonal_pattern(n));
}

void Sum::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  // 0 + s1 u1 + s2 u2 ..., element by element (plain loops: the signals are short, and
  // Eigen's expressions on dynamic sizes cost more than the sums).
  double* const out = y.data();
  const Eigen::Index n = y.size();
  for (Eigen::Index j = 0; j < n; ++j) out[j] = 0.0;
  for (std::size_t i = 0; i < signs_.size(); ++i) {
    const double* u = ctx.input(static_cast<int>(i)).data();
    const double s = signs_[i];
    for (Eigen::Index j = 0; j < n; ++j) out[j] += s * u[j];
  }
}

void Sum::calc_jacobian(const Context&, const BlockJacobian& J) const {
  for (std::size_t i = 0; i < signs_.size(); ++i)
    J.values(JacobianPart::dy_du(0, static_cast<int>(i))).setConstant(signs_[i]);
}

BlockType Sum::type() {
  ParamList<Settings> p;
  p.add(&Settings::signs, ParamSpec::string("signs", "++", {}, "one '+' or '-' per input"));
  p.add(&Settings::size, ParamSpec::integer("size", 1, "size of every input and of y").at_least(1).at_most(1e6));
  return make_block_type<Sum>("sum", "y = +/- u1 +/- u2 ... (signs as a string, e.g. \"+-\")", std::move(p),
                              BlockRole::operator_);
}

}  // namespace blocksim::blocks
