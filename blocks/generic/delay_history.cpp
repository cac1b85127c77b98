#include "blocks/generic/delay_history.hpp"

#include <cmath>

namespace blocksim::blocks {

DelayHistory::DelayHistory(int n) : n_(static_cast<std::size_t>(n)) {
  t.reserve(1024);
  u.reserve(1024 * n_);
}

void DelayHistory::reset() {
  t.clear();
  u.clear();
  first = 0;
}

bool DelayHistory::record(double tn, const Eigen::Ref<const Eigen::VectorXd>& un, double keep) {
  // A second point at the same time (an event's other side) ends the stretch the
  // polynomial is taken on, jump or kink. It is a jump when the values differ by more than
  // rounding: a loop through the delay would otherwise propagate rounding as jumps, a
  // delay apart, for ever.
  bool jump = false;
  if (!t.empty() && t.back() == tn) {
    const double* last = u.data() + u.size() - n_;
    for (std::size_t i = 0; i < n_; ++i)
      jump = jump || std::abs(un[static_cast<Eigen::Index>(i)] - last[i]) > 1e-12 * (1.0 + std::abs(last[i]));
  }
  t.push_back(tn);
  u.insert(u.end(), un.data(), un.data() + un.size());
  // Drop what no evaluation can reach any more, keeping kPoints before it for the
  // polynomial; in bulk, when the dead part is as large as the live one: amortised O(1).
  const double horizon = tn - keep;
  while (first + kPoints < t.size() && t[first + kPoints] < horizon) ++first;
  if (first > 256 && first * 2 > t.size()) {
    t.erase(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(first));
    u.erase(u.begin(), u.begin() + static_cast<std::ptrdiff_t>(first * n_));
    first = 0;
  }
  return jump;
}

void DelayHistory::value_at(std::size_t k, double td, Eigen::Ref<Eigen::VectorXd> y) const {
  // The stretch of points around k between two jumps (a time twice): [lo, hi].
  std::size_t lo = k, hi = k;
  while (lo > first && t[lo - 1] != t[lo] && k - lo < kPoints / 2 - 1) --lo;
  while (hi + 1 < t.size() && t[hi + 1] != t[hi] && hi - lo < kPoints - 1) ++hi;
  while (lo > first && t[lo - 1] != t[lo] && hi - lo < kPoints - 1) --lo;
  const std::size_t m = hi - lo + 1;
  std::size_t order[kPoints];
  for (std::size_t j = 0, a = k, b = k + 1; j < m; ++j) {
    const bool take_lower =
        a >= lo && a != static_cast<std::size_t>(-1) && (b > hi || std::abs(td - t[a]) <= std::abs(t[b] - td));
    order[j] = take_lower ? a-- : b++;
  }
  double c[kPoints];
  for (std::size_t e = 0; e < n_; ++e) {
    for (std::size_t j = 0; j < m; ++j) c[j] = u[order[j] * n_ + e];
    for (std::size_t level = 1; level < m; ++level)
      for (std::size_t j = m - 1; j >= level; --j) c[j] = (c[j] - c[j - 1]) / (t[order[j]] - t[order[j - level]]);
    double v = c[m - 1];
    for (std::size_t j = m - 1; j-- > 0;) v = c[j] + (td - t[order[j]]) * v;
    y[static_cast<Eigen::Index>(e)] = v;
  }
}

}  // namespace blocksim::blocks
