// from_file: a time series read from a file, as a source. `data` names it:
//   {"type": "csv", "file": "measured.csv", "time": "t", "columns": ["tau[0]", "tau[1]"]}
//     (a header row names the columns; "time" defaults to "t"), or
//   {"type": "hdf5", "file": "signals.h5", "time": "/t", "dataset": "/signals/plant.y"}
//     (a float64 dataset of one row per time, 1-D or 2-D; "time" defaults to "/t").
//   The file is relative to the diagram and must be inside the diagram's folder. A run's own
//   signals.csv or signals.h5 is valid input: times increase strictly except at an event,
//   where a time appears twice (the values just before and just after it): a jump.
//   outputs: y (one element per column), no inputs, no states.
//   interpolation between samples: "linear" (default), "zoh" (each sample held until the
//     next: a time breakpoint at every sample) or "pchip" (monotone cubic, scipy's
//     PchipInterpolator, on each stretch between jumps). Every jump is a time breakpoint.
//   extrapolation outside [t_first, t_last]: "clip" (the end values, default), "linear"
//     (the end segment continued; zoh holds) or "error" (the run fails at the time).
#pragma once

#include <vector>

#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class FromFile final : public Block {
 public:
  struct Settings {
    nlohmann::json data;
    std::string interpolation, extrapolation;
  };
  explicit FromFile(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void time_breakpoints(double t0, double t1, std::vector<double>& out) const override;
  // A source: its output depends on t only, every partial derivative is zero.
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context&, const BlockJacobian&) const override {}
  static BlockType type();

 private:
  std::vector<double> times_;  // non-decreasing; a time twice is a jump
  Eigen::MatrixXd values_;     // a row per time
  Eigen::MatrixXd slopes_;     // pchip: dy/dt at each sample (of its stretch)
  std::vector<double> breakpoints_;
  bool zoh_, pchip_, clip_, error_;
};

}  // namespace blocksim::blocks
