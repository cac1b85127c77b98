// Plots: PNG, SVG or PDF figures drawn by gnuplot from a run's signals.csv, as described by
// the diagram's "plots" section (checked when the diagram is read: framework/loader/plot_spec.hpp):
//
//   "plots": [{"file": "errors.png", "title": "Tracking errors",
//              "panels": [{"ylabel": "e1 [rad]", "skip_until": 0.05,
//                          "series": [{"signal": "tracking_error.y[0]", "label": "e1"}]}]}]
//
// Each panel is one graph (stacked vertically, time on the x axis); "skip_until" hides the
// start of the run (e.g. an observer's peaking) so the interesting scale shows; "yrange":
// [lo, hi] fixes the axis; "log_y": true draws |y| on a logarithmic axis. A series with
// "dashed": true is drawn dashed. Several runs can be overlaid: then each run has its colour
// (ten-colour palette) and each series its dash pattern. The script plots.gp uses absolute
// paths, so it reruns from any folder.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "framework/core/diagnostics.hpp"

namespace blocksim {

struct Comparison;
struct SweepSpec;

struct PlotRun {
  std::filesystem::path dir;  // holds signals.csv
  std::string label;          // legend suffix when overlaying runs ("" for one run)
};

// Writes the figures (PNG, SVG or PDF by each "file"'s extension) and plots.gp into out_dir
// and returns the figures' paths. Throws std::runtime_error when
// gnuplot is missing (saying how to install it) or fails.
std::vector<std::filesystem::path> make_plots(const nlohmann::json& plots, const std::vector<PlotRun>& runs,
                                              const std::filesystem::path& out_dir);

// The plots drawn for a diagram without a "plots" section: its logged columns grouped by
// port ("plant.y[0]", "plant.y[1]" -> one panel "plant.y"), six panels per figure
// (signals.png, signals_2.png, ...).
nlohmann::json default_plots(const std::vector<std::string>& columns);

// The header of a signals.csv (column names). Throws std::runtime_error when unreadable.
std::vector<std::string> csv_columns(const std::filesystem::path& csv);

// Work-precision plot (max relative error against RHS evaluations and against wall time,
// log-log, one point per configuration that finished) and error-over-time plot.
std::vector<std::filesystem::path> make_comparison_plots(const Comparison& c, const std::filesystem::path& out_dir);

// The Bode plot of a `blocksim linearize --bode` table (bode.csv: omega, then magnitude and
// phase per pair): bode.png and bode.gp in out_dir, one colour per pair. Returns the PNG.
std::filesystem::path make_bode_plot(const std::filesystem::path& csv, const std::vector<std::string>& pairs,
                                     const std::filesystem::path& out_dir);

// A sweep's plots, from its summary.csv (failed runs have no values: they are marked at
// their x, "x 2 failed", and counted in the titles): each metric against each
// grid axis with more than one value (the value largest in magnitude over the other axes and samples,
// one line per value of a second grid axis), and a histogram of each metric when the sweep
// has random axes; a metric of several elements has a panel per element. sweep_<metric>_vs_<axis>.png /
// sweep_<metric>_histogram.png with their data (.csv) and sweep_plots.gp in dir/plots/. Throws std::runtime_error when
// gnuplot fails.
std::vector<std::filesystem::path> make_sweep_plots(const std::filesystem::path& dir, const SweepSpec& spec);

// `s` as a gnuplot single-quoted string literal: quotes doubled; inside single quotes
// gnuplot expands no backslash escapes, backquotes or macros. A control character (a newline
// would end the command and let the next line run as gnuplot code, `!cmd` included) is
// refused with std::invalid_argument: labels are checked for them when a diagram is loaded.
std::string gnuplot_string(const std::string& s);

// The gnuplot program used (BLOCKSIM_GNUPLOT overrides "gnuplot").
std::string gnuplot_command();

}  // namespace blocksim
