// The recorded past of a delay block's input (transport_delay, variable_delay): the times
// the engine recorded it at (non-decreasing; a time twice ends a stretch: an event's two
// sides), the values, and the polynomial through the recorded points nearest a past time.
#pragma once

#include <Eigen/Core>

#include <vector>

namespace blocksim::blocks {

struct DelayHistory {
  // Points the interpolating polynomial goes through: degree 5, as BDF's highest order, so
  // the delayed signal is as accurate as the steps it was recorded at (a cubic made the
  // delayed x'(t) = -x(t - 1) wrong by 8e-5 at t = 5 with rtol 1e-10: the quartic piece it
  // reads there is not a cubic).
  static constexpr std::size_t kPoints = 6;

  std::vector<double> t, u;  // u: `n` values per time
  std::size_t first = 0;     // points before it are dropped (erased in bulk)

  explicit DelayHistory(int n);
  void reset();
  // Records u at t (Block::record_history); returns true when it is a jump: a second point
  // at t whose values differ by more than rounding. Forgets what is older than t - keep.
  bool record(double t, const Eigen::Ref<const Eigen::VectorXd>& u, double keep);
  bool empty() const { return first >= t.size(); }
  // The polynomial through up to kPoints points of the stretch around point k (between two
  // times recorded twice), at td: Newton's form, nearest points first (exact at k, exactly
  // constant on a constant stretch, well conditioned where two points are close). Past the
  // last point it extrapolates (a variable delay shorter than the step).
  void value_at(std::size_t k, double td, Eigen::Ref<Eigen::VectorXd> y) const;

 private:
  std::size_t n_;
};

}  // namespace blocksim::blocks
