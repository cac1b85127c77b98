#include "blocks/generic/switch_block.hpp"

namespace blocksim::blocks {

Switch::Switch(const Settings& s) : threshold_(s.threshold) {
  u1_ = declare_input("u1", s.size, "size");
  control_ = declare_input("control", 1);
  u2_ = declare_input("u2", s.size, "size");
  declare_output("y", s.size, Feedthrough::of({u1_, u2_}), "size");
  declare_sparsity(JacobianPart::dy_du(0, u1_), diagonal_pattern(s.size));
  declare_sparsity(JacobianPart::dy_du(0, u2_), diagonal_pattern(s.size));
  declare_modes(Eigen::VectorXi::Zero(1));
  declare_zero_crossings({"control"});
}

void Switch::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y = ctx.mode(0) ? ctx.input(u1_) : ctx.input(u2_);
}

void Switch::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  g[0] = ctx.input(control_)[0] - threshold_;
}

bool Switch::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                          Eigen::Ref<Eigen::VectorXd>) const {
  int m;
  if (crossed && crossed[0] != 0)
    m = crossed[0] > 0 ? 1 : 0;  // at the threshold itself the direction decides
  else
    m = ctx.input(control_)[0] >= threshold_ ? 1 : 0;
  const bool changed = m != modes[0];
  modes[0] = m;
  return changed;
}

void Switch::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  J.values(JacobianPart::dy_du(0, ctx.mode(0) ? u1_ : u2_)).setOnes();
}

BlockType Switch::type() {
  ParamList<Settings> p;
  p.add(&Settings::threshold, ParamSpec::number("threshold", 0.0, "u1 passes while control >= threshold"));
  p.add(&Settings::size, ParamSpec::integer("size", 1, "size of u1, u2 and y").at_least(1).at_most(1e6));
  return make_block_type<Switch>("switch", "y = u1 while control >= threshold, else u2 (events at the switches)",
                                 std::move(p));
}

}  // namespace blocksim::blocks
