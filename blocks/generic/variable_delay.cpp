#include "blocks/generic/variable_delay.hpp"

#include <algorithm>

namespace blocksim::blocks {

VariableDelay::VariableDelay(const Settings& s) : max_delay_(s.max_delay) {
  const int n = elementwise_size(s.size, {&s.initial});
  initial_ = broadcast(s.initial, n, "one per element");
  u_ = declare_input("u", n, "size");
  tau_ = declare_input("tau", 1, "the delay [s], clipped to [0, max_delay]");
  declare_output("y", n, Feedthrough::of({tau_}), "size");
  history_ = declare_scratch([n] { return DelayHistory(n); });
}

void VariableDelay::reset_history(const Context& ctx) const { ctx.scratch(history_).reset(); }

bool VariableDelay::record_history(const Context& ctx, double t) const {
  ctx.scratch(history_).record(t, ctx.input(u_), 2 * max_delay_);
  return false;  // its jumps are not made breakpoints (the delay they reappear after varies)
}

void VariableDelay::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const DelayHistory& h = ctx.scratch(history_);
  const double tau = std::clamp(ctx.input(tau_)[0], 0.0, max_delay_);
  const double td = ctx.time() - tau;
  const auto begin = h.t.begin() + static_cast<std::ptrdiff_t>(h.first);
  const auto it = std::upper_bound(begin, h.t.end(), td);  // the last point at or before td
  if (it == begin) {
    y = initial_;  // t - tau is before the run's start (or nothing is recorded yet)
    return;
  }
  h.value_at(static_cast<std::size_t>(it - h.t.begin()) - 1, td, y);
}

BlockType VariableDelay::type() {
  ParamList<Settings> p;
  p.add(&Settings::max_delay,
        ParamSpec::number("max_delay", std::nullopt, "the longest delay [s] (tau is clipped to it)")
            .positive()
            .at_most(1e9));
  p.add(&Settings::initial, ParamSpec::vector("initial", 0.0, "the output while t - tau is before the run's start"));
  p.add(&Settings::size,
        ParamSpec::integer("size", 1, "signal size when initial is a number").at_least(1).at_most(1e6));
  return make_block_type<VariableDelay>("variable_delay", "y(t) = u(t - tau(t)), the delay an input", std::move(p),
                                        BlockRole::other);
}

}  // namespace blocksim::blocks
