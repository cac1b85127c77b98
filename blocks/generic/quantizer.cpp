#include "blocks/generic/quantizer.hpp"

#include <cmath>

#include "framework/solve/settings.hpp"

namespace blocksim::blocks {

Quantizer::Quantizer(const Settings& s) : q_(s.interval), events_(s.zero_crossings) {
  const int n = s.size.value;
  u_ = declare_input("u", n, "size");
  declare_output("y", n, Feedthrough::of({u_}), "size");
  declare_sparsity(JacobianPart::dy_du(0, u_), {});
  if (events_) {
    declare_modes(Eigen::VectorXi::Zero(n));
    std::vector<std::string> names;
    for (int i = 0; i < n; ++i) {
      names.push_back("down[" + std::to_string(i) + "]");
      names.push_back("up[" + std::to_string(i) + "]");
    }
    declare_zero_crossings(std::move(names));
  }
}

int Quantizer::level_of(double u) const {
  const double l = std::round(u / q_);
  if (!(std::abs(l) < 2e9))
    throw SimulationError("quantizer: input " + fmt_number(u) + " is " + fmt_number(l) + " levels of " +
                          fmt_number(q_) + " away from 0 (at most 2e9 with zero_crossings)");
  return static_cast<int>(l);
}

void Quantizer::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const auto u = ctx.input(u_);
  for (Eigen::Index i = 0; i < y.size(); ++i)
    y[i] = events_ ? q_ * ctx.mode(static_cast<int>(i)) : q_ * std::round(u[i] / q_);
}

void Quantizer::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  const auto u = ctx.input(u_);
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    const double level = ctx.mode(static_cast<int>(i));
    g[2 * i] = u[i] - (level - 0.5) * q_;      // falls through zero: one level down
    g[2 * i + 1] = u[i] - (level + 0.5) * q_;  // rises through zero: one level up
  }
}

bool Quantizer::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                             Eigen::Ref<Eigen::VectorXd>) const {
  if (!events_) return false;
  const auto u = ctx.input(u_);
  bool changed = false;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    int m;
    // At a boundary the crossing's direction decides; elsewhere the value does.
    if (crossed[2 * i] < 0)
      m = modes[i] - 1;
    else if (crossed[2 * i + 1] > 0)
      m = modes[i] + 1;
    else
      m = level_of(u[i]);
    changed = changed || m != modes[i];
    modes[i] = m;
  }
  return changed;
}

BlockType Quantizer::type() {
  ParamList<Settings> p;
  p.add(&Settings::interval,
        ParamSpec::number("interval", std::nullopt, "quantization interval q").positive().example(0.1));
  p.add(&Settings::size, ParamSpec::integer("size", 1, "signal size").at_least(1).at_most(1e6));
  p.add(&Settings::zero_crossings,
        ParamSpec::boolean("zero_crossings", true, "locate the level changes as events (modes)"));
  return make_block_type<Quantizer>("quantizer", "rounds to a multiple of the interval: y = q round(u / q)",
                                    std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
