#include "blocks/generic/transport_delay.hpp"

#include <algorithm>
#include <cmath>

namespace blocksim::blocks {

TransportDelay::TransportDelay(const Settings& s) : delay_(s.delay) {
  const int n = elementwise_size(s.size, {&s.initial});
  initial_ = broadcast(s.initial, n, "one per element");
  u_ = declare_input("u", n, "size");
  declare_output("y", n, Feedthrough::none(), "size");
  history_ = declare_scratch([n] { return DelayHistory(n); });
}

void TransportDelay::reset_history(const Context& ctx) const { ctx.scratch(history_).reset(); }

bool TransportDelay::record_history(const Context& ctx, double t) const {
  // Steps are at most a delay long and rows are evaluated as they come: nothing reads
  // further back than two delays.
  return ctx.scratch(history_).record(t, ctx.input(u_), 2 * delay_);
}

void TransportDelay::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const DelayHistory& h = ctx.scratch(history_);
  const double t = ctx.time();
  const auto begin = h.t.begin() + static_cast<std::ptrdiff_t>(h.first);
  // The last recorded point p with t_p + delay <= t (compared so, not as t_p <= t - delay:
  // at a jump's breakpoint t_p + delay the side is then the breakpoint's, to the bit).
  const auto it = std::upper_bound(begin, h.t.end(), t, [&](double tt, double tp) { return tt < tp + delay_; });
  if (it == begin) {
    y = initial_;  // t - delay is before the run's start
    return;
  }
  h.value_at(static_cast<std::size_t>(it - h.t.begin()) - 1, t - delay_, y);
}

BlockType TransportDelay::type() {
  ParamList<Settings> p;
  p.add(&Settings::delay,
        ParamSpec::number("delay", std::nullopt, "the delay tau [s]").positive().at_most(1e9).example(0.1));
  p.add(&Settings::initial, ParamSpec::vector("initial", 0.0, "the output while t - delay is before the run's start"));
  p.add(&Settings::size,
        ParamSpec::integer("size", 1, "signal size when initial is a number").at_least(1).at_most(1e6));
  return make_block_type<TransportDelay>("transport_delay", "y(t) = u(t - delay): a sensor or network lag",
                                         std::move(p), BlockRole::other);
}

}  // namespace blocksim::blocks
