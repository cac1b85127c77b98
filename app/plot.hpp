// Plots: PNG figures drawn by gnuplot (pngcairo) from a run's signals.csv, as described by
// the diagram's "plots" section (checked when the diagram is read: framework/loader/plot_spec.hpp):
//
//   "plots": [{"file": "errors.png", "title": "Tracking errors",
//              "panels": [{"ylabel": "e1 [rad]", "skip_until": 0.05,
//                          "series": [{"signal": "tracking_error.y[0]", "label": "e1"}]}]}]
//
// Each panel is one graph (stacked vertically, time on the x axis); "skip_until" hides the
// start of the run (e.g. an observer's peaking) so the interesting scale shows; "yrange":
// [lo, hi] fixes the axis. Several runs can be overlaid, one curve per run and series.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "framework/diagnostics.hpp"

namespace blocksim {

struct Comparison;

struct PlotRun {
  std::filesystem::path dir;  // holds signals.csv
  std::string label;          // legend suffix when overlaying runs ("" for one run)
};

// Writes the PNGs into out_dir and returns their paths. Throws std::runtime_error when
// gnuplot is missing (saying how to install it) or fails.
std::vector<std::filesystem::path> make_plots(const nlohmann::json& plots,
                                              const std::vector<PlotRun>& runs,
                                              const std::filesystem::path& out_dir);

// Work-precision plot (max relative error against RHS evaluations and against wall time,
// log-log, one point per configuration that finished) and error-over-time plot.
std::vector<std::filesystem::path> make_comparison_plots(const Comparison& c,
                                                         const std::filesystem::path& out_dir);

// `s` as a gnuplot single-quoted string literal: quotes doubled; inside single quotes
// gnuplot expands no backslash escapes, backquotes or macros. A control character (a newline
// would end the command and let the next line run as gnuplot code, `!cmd` included) is
// refused with std::invalid_argument: labels are checked for them when a diagram is loaded.
std::string gnuplot_string(const std::string& s);

// The gnuplot program used (BLOCKSIM_GNUPLOT overrides "gnuplot").
std::string gnuplot_command();

}  // namespace blocksim
