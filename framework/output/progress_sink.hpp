// A progress line for long runs: simulated time, percent, steps, events, wall time and an
// estimate of the time left, redrawn in place (carriage return) a few times a second on a
// terminal. Nothing is shown for runs shorter than `delay` seconds; the line is cleared at
// the end so the run's summary stands alone.
#pragma once

#include <ostream>
#include <string>

#include "framework/solve/result_sink.hpp"

namespace blocksim {

class ProgressSink final : public ResultSink {
 public:
  explicit ProgressSink(std::ostream& out, double delay = 1.0, std::string label = "")
      : out_(out), delay_(delay), label_(std::move(label)) {}
  void write(const RowBlock&) override {}
  void progress(const RunProgress& p) override;
  void finish(const SimulationResult& r) override;

  // The line for p (no carriage return): "t = 2.5 / 5 s  50%  steps 1200  ...".
  static std::string format(const RunProgress& p);

 private:
  std::ostream& out_;
  double delay_, last_ = -1;
  std::string label_;
  int drawn_ = 0;
  std::size_t width_ = 0;
};

}  // namespace blocksim
