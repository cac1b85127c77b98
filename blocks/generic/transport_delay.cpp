#include "blocks/generic/transport_delay.hpp"

#include <algorithm>
#include <cmath>

namespace blocksim::blocks {

namespace {
// Points the interpolating polynomial goes through: degree 5, as BDF's highest order, so
// the delayed signal is as accurate as the steps it was recorded at (a cubic made the
// delayed x'(t) = -x(t - 1) wrong by 8e-5 at t = 5 with rtol 1e-10: the quartic piece it
// reads there is not a cubic).
constexpr std::size_t kPoints = 6;
}  // namespace

TransportDelay::TransportDelay(const Settings& s) : delay_(s.delay) {
  const int n = elementwise_size(s.size, {&s.initial});
  initial_ = broadcast(s.initial, n, "one per element");
  u_ = declare_input("u", n, "size");
  declare_output("y", n, Feedthrough::none(), "size");
  history_ = declare_scratch([n] {
    History h;
    h.t.reserve(1024);
    h.u.reserve(1024 * static_cast<std::size_t>(n));
    return h;
  });
}

void TransportDelay::reset_history(const Context& ctx) const {
  History& h = ctx.scratch(history_);
  h.t.clear();
  h.u.clear();
  h.first = 0;
}

bool TransportDelay::record_history(const Context& ctx, double t) const {
  History& h = ctx.scratch(history_);
  const auto u = ctx.input(u_);
  const auto n = static_cast<std::size_t>(u.size());
  // A second point at the same time (an event's other side) ends the stretch the
  // polynomial is taken on, jump or kink. It is a jump when the values differ by more than
  // rounding: a loop through the delay would otherwise propagate rounding as jumps, a
  // delay apart, for ever.
  bool jump = false;
  if (!h.t.empty() && h.t.back() == t) {
    const double* last = h.u.data() + h.u.size() - n;
    for (std::size_t i = 0; i < n; ++i)
      jump = jump || std::abs(u[static_cast<Eigen::Index>(i)] - last[i]) > 1e-12 * (1.0 + std::abs(last[i]));
  }
  h.t.push_back(t);
  h.u.insert(h.u.end(), u.data(), u.data() + u.size());
  // Drop what no evaluation can reach any more: before t - 2 delay (steps are at most a
  // delay long, and rows are evaluated as they come), keeping kPoints before it for the
  // polynomial. In bulk, when the dead part is as large as the live one: amortised O(1).
  const double horizon = t - 2 * delay_;
  while (h.first + kPoints < h.t.size() && h.t[h.first + kPoints] < horizon) ++h.first;
  if (h.first > 256 && h.first * 2 > h.t.size()) {
    h.t.erase(h.t.begin(), h.t.begin() + static_cast<std::ptrdiff_t>(h.first));
    h.u.erase(h.u.begin(), h.u.begin() + static_cast<std::ptrdiff_t>(h.first * n));
    h.first = 0;
  }
  return jump;
}

void TransportDelay::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const History& h = ctx.scratch(history_);
  const double t = ctx.time();
  const auto begin = h.t.begin() + static_cast<std::ptrdiff_t>(h.first);
  // The last recorded point p with t_p + delay <= t (compared so, not as t_p <= t - delay:
  // at a jump's breakpoint t_p + delay the side is then the breakpoint's, to the bit).
  const auto it = std::upper_bound(begin, h.t.end(), t, [&](double tt, double tp) { return tt < tp + delay_; });
  if (it == begin) {
    y = initial_;  // t - delay is before the run's start
    return;
  }
  const auto k = static_cast<std::size_t>(it - h.t.begin()) - 1;
  // The stretch of points around k between two jumps (a time twice): [lo, hi].
  std::size_t lo = k, hi = k;
  while (lo > h.first && h.t[lo - 1] != h.t[lo] && k - lo < kPoints / 2 - 1) --lo;
  while (hi + 1 < h.t.size() && h.t[hi + 1] != h.t[hi] && hi - lo < kPoints - 1) ++hi;
  while (lo > h.first && h.t[lo - 1] != h.t[lo] && hi - lo < kPoints - 1) --lo;
  const double td = t - delay_;
  const auto n = static_cast<Eigen::Index>(y.size());
  const std::size_t m = hi - lo + 1;
  // Newton's form of the polynomial through the points, nearest first (k, then outwards):
  // exact at k, exactly constant on a constant stretch (its divided differences are 0),
  // and well conditioned where two points are close.
  std::size_t order[kPoints];
  for (std::size_t j = 0, a = k, b = k + 1; j < m; ++j) {
    const bool take_lower =
        a >= lo && a != static_cast<std::size_t>(-1) && (b > hi || std::abs(td - h.t[a]) <= std::abs(h.t[b] - td));
    order[j] = take_lower ? a-- : b++;
  }
  double c[kPoints];
  for (Eigen::Index e = 0; e < n; ++e) {
    for (std::size_t j = 0; j < m; ++j)
      c[j] = h.u[order[j] * static_cast<std::size_t>(n) + static_cast<std::size_t>(e)];
    for (std::size_t level = 1; level < m; ++level)
      for (std::size_t j = m - 1; j >= level; --j) c[j] = (c[j] - c[j - 1]) / (h.t[order[j]] - h.t[order[j - level]]);
    double v = c[m - 1];
    for (std::size_t j = m - 1; j-- > 0;) v = c[j] + (td - h.t[order[j]]) * v;
    y[e] = v;
  }
}

BlockType TransportDelay::type() {
  ParamList<Settings> p;
  p.add(&Settings::delay, ParamSpec::number("delay", std::nullopt, "the delay tau [s]").positive().at_most(1e9));
  p.add(&Settings::initial, ParamSpec::vector("initial", 0.0, "the output while t - delay is before the run's start"));
  p.add(&Settings::size,
        ParamSpec::integer("size", 1, "signal size when initial is a number").at_least(1).at_most(1e6));
  return make_block_type<TransportDelay>("transport_delay", "y(t) = u(t - delay): a sensor or network lag",
                                         std::move(p), BlockRole::other);
}

}  // namespace blocksim::blocks
