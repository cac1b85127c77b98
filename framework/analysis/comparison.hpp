// Solver comparison: one diagram run once per solver configuration and once with a
// reference configuration; each run's logged signals are interpolated onto the reference's
// output grid and compared. A configuration that fails is reported with its reason (and
// its error up to where it got), never dropped.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "framework/solve/compiled_diagram.hpp"
#include "framework/solve/settings.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {

struct SolverConfig {
  std::string label;  // as given: "bdf:rtol=1e-6"
  SolverSettings settings;
};

// "method[:key=value[,key=value...]]", keys rtol, atol, dt, max_step, initial_step,
// max_steps; unspecified values come from `run`'s solver, and the values are checked over
// `run`'s time span. Throws InputError naming `what`.
SolverConfig parse_solver_config(const std::string& text, const SimulationSettings& run,
                                 const std::string& what = "--solvers");

struct ComparisonRow {
  std::string label;
  SolverSettings settings;  // what the run used (rtol and atol, or dt)
  bool complete = false;
  std::string failure;
  double t_reached = 0.0;
  SolverStats stats;
  long rhs_evals = 0;  // engine count: every call, Jacobian columns included
  long events = 0;
  double wall_time = 0.0;
  double max_abs_error = 0.0;  // over all logged signals and grid times
  std::string max_abs_signal;
  double max_rel_error = 0.0;  // error / max |reference signal|
  std::string max_rel_signal;
  double rms_rel_error = 0.0;
  // Against the diagram's reference solution, when it has one at t_final: the significant
  // correct digits, -log10 of the largest relative error over its elements (the Test Set
  // for IVP Solvers' scd), and the element with that error. NaN without one.
  double scd = std::numeric_limits<double>::quiet_NaN();
  std::string scd_element;
  std::vector<double> error_over_time;  // max relative error at each grid time (NaN past the end)
  // "ok", or "inaccurate" when the largest relative error is above `limit` or not finite
  // (a run that finished but blew up, like explicit Euler past its stability limit).
  std::string verdict(double limit) const {
    return std::isfinite(max_rel_error) && max_rel_error <= limit ? "ok" : "inaccurate";
  }
};

struct Comparison {
  std::string diagram;
  double inaccurate_above = 0.1;     // largest relative error a run may have and still be "ok"
  std::vector<std::string> signals;  // the compared columns
  ComparisonRow reference;
  std::vector<double> grid;
  std::vector<ComparisonRow> rows;
  std::string reference_source;  // where the reference solution's values come from ("": none)
  nlohmann::json to_json() const;
  std::string to_markdown() const;
  std::string to_csv() const;
  std::string to_text() const;  // the printed table
};

// `signals` restricts the comparison to logged columns that start with one of these
// prefixes ("plant.y", "tracking_error.y[1]"); empty: every logged column.
Comparison compare_solvers(const CompiledDiagram& d, const SimulationSettings& base, const SolverConfig& reference,
                           const std::vector<SolverConfig>& configs, const std::vector<std::string>& signals = {},
                           StopToken stop = {}, const ReferenceSolution* known = nullptr);

}  // namespace blocksim
