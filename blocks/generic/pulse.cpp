#include "blocks/generic/pulse.hpp"

#include <cmath>

namespace blocksim::blocks {

Pulse::Pulse(const Settings& s)
    : amplitude_(s.amplitude), low_(s.low), period_(s.period), duty_(s.duty), delay_(s.delay) {
  if (low_.size() == 1 && amplitude_.size() > 1) low_ = Eigen::VectorXd::Constant(amplitude_.size(), low_[0]);
  if (low_.size() != amplitude_.size())
    reject(s.low,
           "has " + std::to_string(low_.size()) + " elements, amplitude has " + std::to_string(amplitude_.size()));
  declare_output("y", static_cast<int>(amplitude_.size()), Feedthrough::none(), "len(amplitude)");
}

// The edges are computed as delay + k period (and + duty period); at such an instant the
// division below can land a rounding below k, so the phase is taken with a nudge of 1e-9
// of a period: an edge's own instant is after the edge, as the breakpoint says.
bool Pulse::high_at(double t) const {
  if (t < delay_ - 1e-9 * period_) return false;
  const double cycles = (t - delay_) / period_ + 1e-9;
  const double phase = cycles - std::floor(cycles);
  return phase < duty_;
}

void Pulse::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y = high_at(ctx.time()) ? amplitude_ : low_;
}

void Pulse::time_breakpoints(double t0, double t1, std::vector<double>& out) const {
  const double k0 = std::max(0.0, std::floor((t0 - delay_) / period_));
  for (double k = k0;; ++k) {
    const double rise = delay_ + k * period_, fall = delay_ + (k + duty_) * period_;
    if (rise >= t1) break;
    if (rise > t0) out.push_back(rise);
    if (fall > t0 && fall < t1) out.push_back(fall);
  }
}

BlockType Pulse::type() {
  ParamList<Settings> p;
  p.add(&Settings::amplitude, ParamSpec::vector("amplitude", 1.0, "the value while the pulse is high"));
  p.add(&Settings::low, ParamSpec::vector("low", 0.0, "the value while it is low"));
  p.add(&Settings::period, ParamSpec::number("period", 1.0, "period [s]").positive());
  p.add(&Settings::duty,
        ParamSpec::number("duty", 0.5, "the fraction of each period it is high").positive().at_most(1));
  p.add(&Settings::delay, ParamSpec::number("delay", 0.0, "the first rising edge [s]").nonnegative());
  return make_block_type<Pulse>("pulse", "periodic pulse train (edges are time breakpoints)", std::move(p),
                                BlockRole::source);
}

}  // namespace blocksim::blocks
