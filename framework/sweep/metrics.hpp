// Metrics of a run, computed from its rows as they stream (a ResultSink): nothing of the
// run is kept but one accumulator per metric column, whatever the run's length.
//
// Every metric reads the logged rows: the output grid plus the two rows of each event, so
// a metric is as fine as the diagram's output interval (a sweep usually sets it with
// "set": {"simulation.output_interval": ...}). A signal "block.port" gives a column per
// element ("e_max[0]", "e_max[1]"); "block.port[i]" one column ("e_max").
//
//   max_abs, max, min   over the window's rows
//   mean, rms           time averages over the window (trapezoidal rule between rows)
//   at                  the value at `time` (linear between the rows around it; at an
//                       event time, the value after the event)
//   final               the last row's value
//   settling_time       the first time from which |x - target| <= band holds to the end
//                       (within the window); +inf when the last row is outside the band
//
// A metric with no row in its window (a run that failed before it) has no value (NaN).
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "framework/solve/result_sink.hpp"
#include "framework/sweep/sweep_spec.hpp"

namespace blocksim {

// The metrics whose signal is not among `columns` (or has no such element).
std::vector<const MetricSpec*> metrics_without_signal(const std::vector<MetricSpec>& metrics,
                                                      const std::vector<std::string>& columns);
// What is wrong with such a metric (a message for its place in the spec, m.where).
std::string missing_signal_message(const MetricSpec& m);
// The summary's metric columns of `metrics` for a diagram logging `columns`; throws
// InputError naming the first metric whose signal is not logged or has no such element.
std::vector<std::string> metric_columns(const std::vector<MetricSpec>& metrics,
                                        const std::vector<std::string>& columns);

class MetricsSink final : public ResultSink {
 public:
  explicit MetricsSink(const std::vector<MetricSpec>& metrics) : metrics_(metrics) {}
  void begin(const LogLayout& layout) override;
  void write(const RowBlock& rows) override;
  // One value per metric column, in metric_columns() order (NaN: no value).
  std::vector<double> values() const;

 private:
  struct Acc {
    const MetricSpec* m = nullptr;
    int column = 0;
    long n = 0;
    double value = std::numeric_limits<double>::quiet_NaN();
    double integral = 0, t_first = 0, t_prev = 0, x_prev = 0;
    bool have_prev = false, done = false;
    double last_outside = -std::numeric_limits<double>::infinity();  // settling: the last row outside the band
    bool outside_now = false;
  };
  void add(Acc& a, double t, double x);
  const std::vector<MetricSpec>& metrics_;
  std::vector<Acc> acc_;
};

}  // namespace blocksim
