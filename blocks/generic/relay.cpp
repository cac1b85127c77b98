#include "blocks/generic/relay.hpp"

namespace blocksim::blocks {

Relay::Relay(const Settings& s)
    : on_(s.on), off_(s.off), on_value_(s.on_value), off_value_(s.off_value), initially_on_(s.initial == "on") {
  if (!(off_ <= on_)) reject(s.off, "= " + fmt_number(off_) + " is above on = " + fmt_number(on_));
  const auto n = static_cast<Eigen::Index>(s.size);
  for (auto* v : {&on_value_, &off_value_}) {
    if (v->size() == 1) *v = Eigen::VectorXd::Constant(n, (*v)[0]);
  }
  if (on_value_.size() != n)
    reject(s.on_value, "has " + std::to_string(on_value_.size()) + " elements, size is " + std::to_string(n));
  if (off_value_.size() != n)
    reject(s.off_value, "has " + std::to_string(off_value_.size()) + " elements, size is " + std::to_string(n));
  u_ = declare_input("u", s.size, "size");
  declare_output("y", s.size, Feedthrough::of({u_}), "size");
  declare_sparsity(JacobianPart::dy_du(0, u_), {});
  declare_modes(Eigen::VectorXi::Constant(n, initially_on_ ? 1 : 0));
  std::vector<std::string> names;
  for (Eigen::Index i = 0; i < n; ++i) {
    names.push_back("on[" + std::to_string(i) + "]");
    names.push_back("off[" + std::to_string(i) + "]");
  }
  declare_zero_crossings(std::move(names));
}

void Relay::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = ctx.mode(static_cast<int>(i)) ? on_value_[i] : off_value_[i];
}

void Relay::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  const auto u = ctx.input(u_);
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    g[2 * i] = u[i] - on_;
    g[2 * i + 1] = u[i] - off_;
  }
}

bool Relay::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                         Eigen::Ref<Eigen::VectorXd>) const {
  const auto u = ctx.input(u_);
  bool changed = false;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    // On when u rose through `on` or is beyond it (at the start), off when it fell through
    // `off` or is below it; between the two the relay holds.
    const bool rose = (crossed && crossed[2 * i] > 0) || u[i] > on_;
    const bool fell = (crossed && crossed[2 * i + 1] < 0) || u[i] < off_;
    int m = modes[i];
    if (rose)
      m = 1;
    else if (fell)
      m = 0;
    changed = changed || m != modes[i];
    modes[i] = m;
  }
  return changed;
}

BlockType Relay::type() {
  ParamList<Settings> p;
  p.add(&Settings::on, ParamSpec::number("on", 0.5, "u at which it turns on (rising)"));
  p.add(&Settings::off, ParamSpec::number("off", -0.5, "u at which it turns off (falling); off <= on"));
  p.add(&Settings::on_value, ParamSpec::vector("on_value", 1.0, "y while on"));
  p.add(&Settings::off_value, ParamSpec::vector("off_value", 0.0, "y while off"));
  p.add(&Settings::size, ParamSpec::integer("size", 1, "signal size").at_least(1).at_most(1e6));
  p.add(&Settings::initial,
        ParamSpec::string("initial", "off", {"off", "on"}, "the state at the start when off < u < on"));
  return make_block_type<Relay>("relay", "on/off switch with hysteresis (events at the switch points)", std::move(p));
}

}  // namespace blocksim::blocks
