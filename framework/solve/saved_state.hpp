// A run's state at one instant, so another run can start there: every continuous state
// (discrete blocks' states and held values among them) and every mode (the switching
// blocks' branches, the discrete blocks' hit counters), and the time. Every run writes
// its final one (final_state.json in the results folder, the attribute "final_state" of
// signals.h5); `blocksim run --initial-state` and `--continue` read it.
//
// In JSON the values are kept by block name, so a file is checked against the diagram it
// is applied to (names, types and sizes), and doubles are written with 17 significant
// digits, so they read back bit for bit:
//   {"blocksim_state": 1, "diagram": "fig5", "t": 5, "complete": true,
//    "blocks": {"plant": {"type": "two_link_arm", "x": [...], "modes": [...]}, ...}}
// and, from a fixed-step run, "step_grid": {"origin": 0, "dt": 1e-4}.
// Blocks with neither states nor modes are not listed.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <limits>
#include <string>
#include <vector>

#include "framework/core/diagnostics.hpp"

namespace blocksim {

class CompiledDiagram;

struct SavedState {
  double t = 0.0;
  Eigen::VectorXd x;       // in the diagram's state layout
  std::vector<int> modes;  // in its mode layout
  bool complete = false;   // whether the run it was saved from completed
  // A fixed-step run's step grid (origin + k dt); NaN when the run was not fixed-step.
  double grid_origin = std::numeric_limits<double>::quiet_NaN();
  double grid_dt = std::numeric_limits<double>::quiet_NaN();
};

nlohmann::json saved_state_json(const CompiledDiagram& d, double t, const Eigen::VectorXd& x,
                                const std::vector<int>& modes, bool complete);

// The state a saved state's JSON gives `d`. Problems (not a saved state, a block missing or
// unknown, another type, a wrong size, a value that is not a finite number or an integer)
// go to `diags` at their JSON paths; false then.
bool read_saved_state(const nlohmann::json& j, const CompiledDiagram& d, SavedState& out, Diagnostics& diags);
// The same of a saved state's text ("not valid JSON" a problem too).
bool read_saved_state(const std::string& text, const CompiledDiagram& d, SavedState& out, Diagnostics& diags);

}  // namespace blocksim
