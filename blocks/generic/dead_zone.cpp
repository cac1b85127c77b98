#include "blocks/generic/dead_zone.hpp"

namespace blocksim::blocks {

DeadZone::DeadZone(const Settings& s) {
  const int n = elementwise_size(s.size, {&s.lower, &s.upper});
  lower_ = broadcast(s.lower, n, "one per element");
  upper_ = broadcast(s.upper, n, "one per element");
  for (int i = 0; i < n; ++i)
    if (!(lower_[i] <= upper_[i]))
      reject(s.upper, "[" + std::to_string(i) + "] = " + fmt_number(upper_[i]) + " is below lower[" +
                          std::to_string(i) + "] = " + fmt_number(lower_[i]));
  u_ = declare_input("u", n, "size");
  declare_output("y", n, Feedthrough::of({u_}), "size");
  declare_sparsity(JacobianPart::dy_du(0, u_), diagonal_pattern(n));
  declare_modes(Eigen::VectorXi::Zero(n));
  std::vector<std::string> names;
  for (int i = 0; i < n; ++i) {
    names.push_back("lower[" + std::to_string(i) + "]");
    names.push_back("upper[" + std::to_string(i) + "]");
  }
  declare_zero_crossings(std::move(names));
}

void DeadZone::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const auto u = ctx.input(u_);
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    const int m = ctx.mode(static_cast<int>(i));
    y[i] = m > 0 ? u[i] - upper_[i] : (m < 0 ? u[i] - lower_[i] : 0.0);
  }
}

void DeadZone::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  const auto u = ctx.input(u_);
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    g[2 * i] = u[i] - lower_[i];
    g[2 * i + 1] = u[i] - upper_[i];
  }
}

bool DeadZone::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                            Eigen::Ref<Eigen::VectorXd>) const {
  const auto u = ctx.input(u_);
  bool changed = false;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    int m;
    // At a located crossing its direction decides; elsewhere the value does. The engine
    // calls again without crossings (to settle, and for the event's rows), where u can be
    // at the edge exactly.
    if (crossed && crossed[2 * i] != 0)
      m = crossed[2 * i] < 0 ? -1 : 0;
    else if (crossed && crossed[2 * i + 1] != 0)
      m = crossed[2 * i + 1] > 0 ? 1 : 0;
    else if (u[i] < lower_[i])
      m = -1;
    else if (u[i] > upper_[i])
      m = 1;
    else  // inside, or at an edge where the mode it had stays (the rows after a crossing)
      m = (u[i] == lower_[i] && modes[i] < 0) || (u[i] == upper_[i] && modes[i] > 0) ? modes[i] : 0;
    changed = changed || m != modes[i];
    modes[i] = m;
  }
  return changed;
}

// dy/du: 1 outside the zone, 0 inside it (by the frozen mode).
void DeadZone::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  auto d = J.values(JacobianPart::dy_du(0, u_));
  for (Eigen::Index i = 0; i < d.size(); ++i) d[i] = ctx.mode(static_cast<int>(i)) != 0 ? 1.0 : 0.0;
}

BlockType DeadZone::type() {
  ParamList<Settings> p;
  p.add(&Settings::lower, ParamSpec::vector("lower", -0.5, "start of the zone (number or vector)"));
  p.add(&Settings::upper, ParamSpec::vector("upper", 0.5, "end of the zone (number or vector)"));
  p.add(&Settings::size,
        ParamSpec::integer("size", 1, "signal size when both edges are numbers").at_least(1).at_most(1e6));
  return make_block_type<DeadZone>("dead_zone", "zero inside [lower, upper], u - edge outside (events at the edges)",
                                   std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
