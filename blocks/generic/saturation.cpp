#include "blocks/generic/saturation.hpp"

#include <algorithm>
#include <cmath>

#include "blocks/arm/model/rigid_arm_model.hpp"

namespace blocksim::blocks {

Saturation::Saturation(const Settings& s) : lower_(s.lower), upper_(s.upper), events_(s.zero_crossings) {
  if (s.effort_limits_of.is_object() && !s.effort_limits_of.empty()) {
    const auto m = model::make_arm_model(s.effort_limits_of);
    const model::JointLimits* lim = m->joint_limits();
    if (!lim) reject(s.effort_limits_of, ": the model (" + m->describe() + ") has no effort limits");
    for (Eigen::Index i = 0; i < lim->effort.size(); ++i)
      if (!(lim->effort[i] > 0))
        reject(s.effort_limits_of, ": joint " + std::to_string(i + 1) + " of " + m->describe() +
                                       " has no effort limit (<limit effort> > 0)");
    upper_ = lim->effort;
    lower_ = -lim->effort;
  }
  Eigen::Index n = s.size;
  if (lower_.size() > 1) n = lower_.size();
  if (upper_.size() > 1) {
    if (lower_.size() > 1 && upper_.size() != lower_.size())
      reject(s.upper, "has " + std::to_string(upper_.size()) + " elements, lower has " + std::to_string(lower_.size()));
    n = upper_.size();
  }
  if (lower_.size() == 1) lower_ = Eigen::VectorXd::Constant(n, lower_[0]);
  if (upper_.size() == 1) upper_ = Eigen::VectorXd::Constant(n, upper_[0]);
  for (Eigen::Index i = 0; i < n; ++i)
    if (!(lower_[i] <= upper_[i]))
      reject(s.upper, "[" + std::to_string(i) + "] = " + fmt_number(upper_[i]) + " is below lower[" +
                          std::to_string(i) + "] = " + fmt_number(lower_[i]));
  u_ = declare_input("u", static_cast<int>(n), "size");
  declare_output("y", static_cast<int>(n), Feedthrough::of({u_}), "size");
  declare_sparsity(JacobianPart::dy_du(0, u_), diagonal_pattern(static_cast<int>(n)));
  if (events_) {
    declare_modes(Eigen::VectorXi::Zero(n));
    std::vector<std::string> names;
    for (Eigen::Index i = 0; i < n; ++i) {
      names.push_back("lower[" + std::to_string(i) + "]");
      names.push_back("upper[" + std::to_string(i) + "]");
    }
    declare_zero_crossings(std::move(names));
  }
}

void Saturation::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const auto u = ctx.input(u_);
  if (!events_) {
    y = u.cwiseMax(lower_).cwiseMin(upper_);
    return;
  }
  // Between the limits (mode 0) y is u: the frozen-mode model the Jacobian and a
  // linearization describe, also where u has gone beyond a limit. Within a hair of a limit
  // (1e-9 relative) y is the limit instead: at a located crossing the root finder returns a
  // time a tolerance past it, where u is that far beyond the limit before the mode changes,
  // and the rows there must not leave the bounds.
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    const int m = ctx.mode(static_cast<int>(i));
    if (m != 0) {
      y[i] = m < 0 ? lower_[i] : upper_[i];
      continue;
    }
    const double lo = lower_[i], hi = upper_[i];
    y[i] = u[i];
    if (u[i] > hi && u[i] - hi <= 1e-9 * std::max(1.0, std::abs(hi))) y[i] = hi;
    if (u[i] < lo && lo - u[i] <= 1e-9 * std::max(1.0, std::abs(lo))) y[i] = lo;
  }
}

void Saturation::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  const auto u = ctx.input(u_);
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    g[2 * i] = u[i] - lower_[i];
    g[2 * i + 1] = u[i] - upper_[i];
  }
}

bool Saturation::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                              Eigen::Ref<Eigen::VectorXd>) const {
  if (!events_) return false;
  const auto u = ctx.input(u_);
  bool changed = false;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    int m;
    // The direction of a crossing decides at the limit itself; elsewhere the value does.
    if (crossed[2 * i] != 0)
      m = crossed[2 * i] < 0 ? -1 : 0;
    else if (crossed[2 * i + 1] != 0)
      m = crossed[2 * i + 1] > 0 ? 1 : 0;
    else
      m = u[i] < lower_[i]
              ? -1
              : (u[i] > upper_[i] ? 1 : (modes[i] != 0 && (u[i] == lower_[i] || u[i] == upper_[i]) ? modes[i] : 0));
    changed = changed || m != modes[i];
    modes[i] = m;
  }
  return changed;
}

// dy/du: 1 between the limits, 0 at a limit (by the frozen mode, or by the value without
// events).
void Saturation::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  auto d = J.values(JacobianPart::dy_du(0, u_));
  const auto u = ctx.input(u_);
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    const bool inside = events_ ? ctx.mode(static_cast<int>(i)) == 0 : (u[i] > lower_[i] && u[i] < upper_[i]);
    d[i] = inside ? 1.0 : 0.0;
  }
}

BlockType Saturation::type() {
  ParamList<Settings> p;
  p.add(&Settings::lower, ParamSpec::vector("lower", -1.0, "lower limit (number or vector)"));
  p.add(&Settings::upper, ParamSpec::vector("upper", 1.0, "upper limit (number or vector)"));
  p.add(&Settings::size,
        ParamSpec::integer("size", 1, "signal size when both limits are numbers").at_least(1).at_most(1e6));
  p.add(&Settings::effort_limits_of,
        ParamSpec::object("effort_limits_of", nlohmann::json::object(),
                          "an arm model ({\"type\": \"urdf\", \"file\": ...}): its joints' effort limits replace "
                          "lower and upper (-effort, +effort)"));
  p.add(&Settings::zero_crossings,
        ParamSpec::boolean("zero_crossings", true, "locate the limit crossings as events (modes)"));
  return make_block_type<Saturation>("saturation", "element-wise limits: y = min(max(u, lower), upper)", std::move(p),
                                     BlockRole::operator_);
}

}  // namespace blocksim::blocks
