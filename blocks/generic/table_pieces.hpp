// The pieces a table's breakpoints cut an input's axis into, shared by lookup_1d and
// lookup_2d: edges e_0 < ... < e_{m-1} make m + 1 pieces, piece j covering [e_{j-1}, e_j)
// (piece 0 everything below e_0, piece m everything from e_{m-1} on). A block with
// breakpoint events keeps each input's piece as a mode, frozen while the solver steps, and
// two zero crossings at the piece's ends tell when the input leaves it.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

namespace blocksim::blocks {

// The piece u is in, by value.
inline int piece_of(const std::vector<double>& edges, double u) {
  return static_cast<int>(std::upper_bound(edges.begin(), edges.end(), u) - edges.begin());
}

// How far past its ends a piece is kept (next_piece): a root-finding tolerance.
inline double edge_tolerance(double edge) { return 1e-9 * std::max(1.0, std::abs(edge)); }
// How far past its ends a piece's crossings lie: less than edge_tolerance (a crossing
// just made is kept), not zero.
inline double crossing_offset(double edge) { return 1e-12 * std::max(1.0, std::abs(edge)); }

// The crossing functions of piece j at u: u - (lower end - offset) and u - (upper end +
// offset); an open end gives a constant of the sign that never crosses. The offset keeps
// them off zero while u rests on an edge (a saturated torque at a breakpoint): CVODE turns
// off a root function that is zero at a restart until it moves away, and one that moved
// away on the far side would never cross.
inline void piece_crossings(const std::vector<double>& edges, int j, double u, double& lower, double& upper) {
  const auto k = static_cast<std::size_t>(j);
  lower = k == 0 ? 1.0 : u - edges[k - 1] + crossing_offset(edges[k - 1]);
  upper = k == edges.size() ? -1.0 : u - edges[k] - crossing_offset(edges[k]);
}

// The piece after an event: one down when the lower crossing fell (crossed_lower < 0), one
// up when the upper one rose. Without a crossing (the engine calls again until nothing
// changes) a piece that still holds u, within a root-finding tolerance of its ends, stays:
// otherwise a crossing just made would be undone by the value a hair on the other side.
inline int next_piece(const std::vector<double>& edges, int now, int crossed_lower, int crossed_upper, double u) {
  const int last = static_cast<int>(edges.size());
  if (crossed_lower < 0) return std::clamp(now - 1, 0, last);
  if (crossed_upper > 0) return std::clamp(now + 1, 0, last);
  const auto j = static_cast<std::size_t>(now);
  const double lo = j == 0 ? -HUGE_VAL : edges[j - 1] - edge_tolerance(edges[j - 1]);
  const double hi = j == edges.size() ? HUGE_VAL : edges[j] + edge_tolerance(edges[j]);
  return u >= lo && u <= hi ? now : piece_of(edges, u);
}

}  // namespace blocksim::blocks
