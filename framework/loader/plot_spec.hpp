// The "plots" section of a diagram: checked when the diagram is read (every command checks
// it the same way), drawn by the command line (app/plot.hpp).
//
//   "plots": [{"file": "errors.png", "title": "Tracking errors",
//              "panels": [{"ylabel": "e1 [rad]", "skip_until": 0.05, "yrange": [-1, 1],
//                          "series": [{"signal": "tracking_error.y[0]", "label": "e1"}]}]}]
// A panel with "x": "plant.y[0]" (and an optional "xlabel") is an XY panel: each series is
// drawn against that column instead of t (a phase plane, q2 against q1).
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "framework/core/diagnostics.hpp"
#include "framework/core/json_path.hpp"

namespace blocksim {

// Fields, types, file names, and text without control characters (text reaches gnuplot).
void check_plot_structure(const nlohmann::json& plots, const JsonPath& path, Diagnostics& diags);

// That every series' signal (and every panel's x) is one of `columns` (the logged columns
// of the run drawn).
void check_plot_signals(const nlohmann::json& plots, const std::vector<std::string>& columns, const JsonPath& path,
                        Diagnostics& diags);

}  // namespace blocksim
