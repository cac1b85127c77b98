#include "blocks/generic/sign_block.hpp"

namespace blocksim::blocks {

namespace {
int sign_of(double v) { return (v > 0) - (v < 0); }
}  // namespace

Sign::Sign(const Settings& s) {
  u_ = declare_input("u", s.size, "size");
  declare_output("y", s.size, Feedthrough::of({u_}), "size");
  declare_sparsity(JacobianPart::dy_du(0, u_), {});
  declare_modes(Eigen::VectorXi::Zero(s.size));
  std::vector<std::string> names;
  for (int i = 0; i < s.size; ++i) names.push_back("u[" + std::to_string(i) + "]");
  declare_zero_crossings(std::move(names));
}

void Sign::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const auto u = ctx.input(u_);
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    const int m = ctx.mode(static_cast<int>(i));
    y[i] = m != 0 ? m : sign_of(u[i]);
  }
}

void Sign::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const { g = ctx.input(u_); }

bool Sign::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                        Eigen::Ref<Eigen::VectorXd>) const {
  const auto u = ctx.input(u_);
  bool changed = false;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    // At a located crossing u is a tolerance from zero on either side: the direction decides.
    // Called again without crossings (to settle, and for the event's rows), an input at zero
    // exactly keeps the mode it has.
    const int m = crossed && crossed[i] != 0 ? crossed[i] : (u[i] != 0 ? sign_of(u[i]) : modes[i]);
    changed = changed || m != modes[i];
    modes[i] = m;
  }
  return changed;
}

BlockType Sign::type() {
  ParamList<Settings> p;
  p.add(&Settings::size, ParamSpec::integer("size", 1, "signal size").at_least(1).at_most(1e6));
  return make_block_type<Sign>("sign", "y = sign(u): -1, 0 or +1 (events where u changes sign)", std::move(p),
                               BlockRole::operator_);
}

}  // namespace blocksim::blocks
