#include "blocks/generic/variable_delay.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace blocksim::blocks {

VariableDelay::VariableDelay(const Settings& s) : min_delay_(s.min_delay), max_delay_(s.max_delay) {
  if (s.min_delay > s.max_delay) reject(s.min_delay, "must not be above max_delay");
  const int n = elementwise_size(s.size, {&s.initial});
  initial_ = broadcast(s.initial, n, "one per element");
  u_ = declare_input("u", n, "size");
  tau_ = declare_input("tau", 1, "the delay [s], clipped to [min_delay, max_delay]");
  declare_output("y", n, Feedthrough::of({tau_}), "size");
  declare_modes(Eigen::VectorXi::Zero(1));  // how many of the input's jumps t - tau has passed
  declare_zero_crossings({"jump"});
  past_ = declare_scratch([n] { return Past(n); });
}

void VariableDelay::reset_history(const Context& ctx) const {
  Past& p = ctx.scratch(past_);
  p.history.reset();
  p.jumps.clear();
  p.dropped = 0;
  p.start_jumped = false;
}

bool VariableDelay::record_history(const Context& ctx, double t) const {
  Past& p = ctx.scratch(past_);
  const auto u = ctx.input(u_);
  const bool first = p.history.empty();
  bool jump = p.history.record(t, u, 2 * max_delay_);
  if (first) {
    p.start = t;
    p.start_jumped = (initial_ - u).cwiseAbs().maxCoeff() > 1e-12 * (1.0 + initial_.cwiseAbs().maxCoeff());
    jump = p.start_jumped;
  }
  if (jump && (p.jumps.empty() || p.jumps.back() != t)) {
    // Jumps older than the history kept can no longer be reached: dropped in bulk.
    if (p.jumps.size() > 32 && p.jumps[p.jumps.size() / 2] < t - 2 * max_delay_) {
      const auto half = static_cast<std::ptrdiff_t>(p.jumps.size() / 2);
      p.jumps.erase(p.jumps.begin(), p.jumps.begin() + half);
      p.dropped += half;
    }
    p.jumps.push_back(t);
  }
  return false;  // no breakpoint: the zero crossing finds where the jump reappears
}

double VariableDelay::jump_time(const Past& p, long k) {
  const long i = k - p.dropped;
  if (i < 0) return -std::numeric_limits<double>::infinity();  // passed long ago, forgotten
  if (i >= static_cast<long>(p.jumps.size())) return std::numeric_limits<double>::infinity();
  return p.jumps[static_cast<std::size_t>(i)];
}

double VariableDelay::delayed_time(const Context& ctx) const {
  return ctx.time() - std::clamp(ctx.input(tau_)[0], min_delay_, max_delay_);
}

void VariableDelay::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  const double tj = jump_time(ctx.scratch(past_), ctx.mode(0));
  // Negative until t - tau reaches the next jump; -1 while there is none to reach.
  g[0] = std::isfinite(tj) ? delayed_time(ctx) - tj : -1.0;
}

bool VariableDelay::update_modes(const Context& ctx, const int*, Eigen::Ref<Eigen::VectorXi> modes,
                                 Eigen::Ref<Eigen::VectorXd>) const {
  const Past& p = ctx.scratch(past_);
  const double td = delayed_time(ctx);
  // The engine locates a crossing at the first time g has changed sign (CVODE's and the
  // fixed-step root finder's), so t - tau is at or past the jump there: counting the jumps
  // at or before t - tau is the mode, at an event and after a breakpoint alike.
  long m = modes[0];
  while (jump_time(p, m) <= td) ++m;
  if (m == modes[0]) return false;
  modes[0] = static_cast<int>(m);
  return true;
}

void VariableDelay::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const Past& p = ctx.scratch(past_);
  const DelayHistory& h = p.history;
  const double td = delayed_time(ctx);
  const long m = ctx.mode(0);
  if (h.empty() || (p.start_jumped ? m == 0 : td < p.start)) {
    y = initial_;  // t - tau has not reached the run's start
    return;
  }
  // The point whose stretch y is read on: the last one at or before td, but on the side of
  // the jumps the mode says: after jump m - 1 (when td is a root tolerance short of it)
  // and before jump m (when td is a tolerance past it; the polynomial extrapolates).
  const auto begin = h.t.begin() + static_cast<std::ptrdiff_t>(h.first);
  const double after = m > 0 ? std::max(td, jump_time(p, m - 1)) : td;
  auto it = std::upper_bound(begin, h.t.end(), after);
  if (const double before = jump_time(p, m); std::isfinite(before))
    it = std::min(it, std::lower_bound(begin, h.t.end(), before) + 1);
  if (it == begin) ++it;  // td before what is kept (tau grew by more than kept): the oldest point
  h.value_at(static_cast<std::size_t>(it - h.t.begin()) - 1, td, y);
}

BlockType VariableDelay::type() {
  ParamList<Settings> p;
  p.add(&Settings::min_delay,
        ParamSpec::number("min_delay", 0.0,
                          "the shortest delay [s] (tau is clipped to it); > 0 keeps every step at most this long")
            .at_least(0.0)
            .at_most(1e9));
  p.add(&Settings::max_delay,
        ParamSpec::number("max_delay", std::nullopt, "the longest delay [s] (tau is clipped to it)")
            .example(1.0)
            .positive()
            .at_most(1e9));
  p.add(&Settings::initial, ParamSpec::vector("initial", 0.0, "the output while t - tau is before the run's start"));
  p.add(&Settings::size,
        ParamSpec::integer("size", 1, "signal size when initial is a number").at_least(1).at_most(1e6));
  return make_block_type<VariableDelay>("variable_delay", "y(t) = u(t - tau(t)), the delay an input", std::move(p),
                                        BlockRole::other);
}

}  // namespace blocksim::blocks
