#include "blocks/generic/backlash.hpp"

namespace blocksim::blocks {

Backlash::Backlash(const Settings& s) : tau_(s.time_constant), n_(elementwise_size(s.size, {&s.width, &s.initial})) {
  half_ = broadcast(s.width, n_, "one per element") / 2;
  for (int i = 0; i < n_; ++i)
    if (!(half_[i] >= 0))
      reject(s.width, "[" + std::to_string(i) + "] = " + fmt_number(2 * half_[i]) + " must be >= 0");
  u_ = declare_input("u", n_, "size");
  declare_output("y", n_, Feedthrough::none(), "size");
  declare_state(broadcast(s.initial, n_, "one per element"));
  declare_sparsity(JacobianPart::dxdot_dx(), diagonal_pattern(n_));
  declare_sparsity(JacobianPart::dxdot_du(u_), diagonal_pattern(n_));
  declare_sparsity(JacobianPart::dy_dx(0), diagonal_pattern(n_));
  declare_modes(Eigen::VectorXi::Zero(n_));
  std::vector<std::string> names;
  for (int i = 0; i < n_; ++i) {
    names.push_back("lower[" + std::to_string(i) + "]");
    names.push_back("upper[" + std::to_string(i) + "]");
  }
  declare_zero_crossings(std::move(names));
}

void Backlash::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { y = ctx.state(); }

void Backlash::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  const auto u = ctx.input(u_);
  const auto x = ctx.state();
  for (int i = 0; i < n_; ++i) {
    const int m = ctx.mode(i);
    xdot[i] = m == 0 ? 0.0 : (u[i] - x[i] - m * half_[i]) / tau_;
  }
}

void Backlash::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  const auto u = ctx.input(u_);
  const auto x = ctx.state();
  for (int i = 0; i < n_; ++i) {
    g[2 * i] = u[i] - x[i] + half_[i];
    g[2 * i + 1] = u[i] - x[i] - half_[i];
  }
}

bool Backlash::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                            Eigen::Ref<Eigen::VectorXd> x) const {
  const auto u = ctx.input(u_);
  bool changed = false;
  for (int i = 0; i < n_; ++i) {
    const double d = u[i] - x[i];
    int m;
    // At a contact edge the crossing's direction decides; elsewhere the gap does.
    if (crossed && crossed[2 * i] != 0)
      m = crossed[2 * i] < 0 ? -1 : 0;
    else if (crossed && crossed[2 * i + 1] != 0)
      m = crossed[2 * i + 1] > 0 ? 1 : 0;
    else if (d < -half_[i])
      m = -1;
    else if (d > half_[i])
      m = 1;
    else  // free, or at an edge where the mode it had stays (the rows after a crossing)
      m = (d == -half_[i] && modes[i] < 0) || (d == half_[i] && modes[i] > 0) ? modes[i] : 0;
    changed = changed || m != modes[i];
    modes[i] = m;
  }
  return changed;
}

void Backlash::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  auto xx = J.values(JacobianPart::dxdot_dx());
  auto xu = J.values(JacobianPart::dxdot_du(u_));
  for (int i = 0; i < n_; ++i) {
    const bool contact = ctx.mode(i) != 0;
    xx[i] = contact ? -1.0 / tau_ : 0.0;
    xu[i] = contact ? 1.0 / tau_ : 0.0;
  }
  J.values(JacobianPart::dy_dx(0)).setOnes();
}

BlockType Backlash::type() {
  ParamList<Settings> p;
  p.add(&Settings::width, ParamSpec::vector("width", 1.0, "total play, >= 0 (number or vector)"));
  p.add(&Settings::initial, ParamSpec::vector("initial", 0.0, "y at the start (number or vector)"));
  p.add(&Settings::time_constant,
        ParamSpec::number("time_constant", 1e-3, "lag of the driven side in contact, s").positive());
  p.add(&Settings::size, ParamSpec::integer("size", 1, "signal size").at_least(1).at_most(1e6));
  return make_block_type<Backlash>("backlash",
                                   "play between driver and driven (first-order contact, events at contact)",
                                   std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
