#include "blocks/generic/abs_block.hpp"

namespace blocksim::blocks {

Abs::Abs(const Settings& s) {
  u_ = declare_input("u", s.size, "size");
  declare_output("y", s.size, Feedthrough::of({u_}), "size");
  declare_sparsity(JacobianPart::dy_du(0, u_), diagonal_pattern(s.size));
  declare_modes(Eigen::VectorXi::Ones(s.size));
  std::vector<std::string> names;
  for (int i = 0; i < s.size; ++i) names.push_back("u[" + std::to_string(i) + "]");
  declare_zero_crossings(std::move(names));
}

void Abs::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const auto u = ctx.input(u_);
  for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = ctx.mode(static_cast<int>(i)) * u[i];
}

void Abs::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const { g = ctx.input(u_); }

bool Abs::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                       Eigen::Ref<Eigen::VectorXd>) const {
  const auto u = ctx.input(u_);
  bool changed = false;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    int m = modes[i];
    if (crossed && crossed[i] != 0)
      m = crossed[i] > 0 ? 1 : -1;  // at zero itself the direction decides
    else if (u[i] != 0)
      m = u[i] > 0 ? 1 : -1;
    changed = changed || m != modes[i];
    modes[i] = m;
  }
  return changed;
}

void Abs::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  auto d = J.values(JacobianPart::dy_du(0, u_));
  for (Eigen::Index i = 0; i < d.size(); ++i) d[i] = ctx.mode(static_cast<int>(i));
}

BlockType Abs::type() {
  ParamList<Settings> p;
  p.add(&Settings::size, ParamSpec::integer("size", 1, "signal size").at_least(1).at_most(1e6));
  return make_block_type<Abs>("abs", "y = |u| (events where u changes sign)", std::move(p));
}

}  // namespace blocksim::blocks
