// Simulation and solver settings: the diagram's "simulation" object, overridable from the
// command line. One validation routine serves both, so a bad value gets the same message
// wherever it came from.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

#include "framework/diagnostics.hpp"

namespace blocksim {

struct SolverSettings {
  std::string method = "bdf";  // bdf | adams | rk4 | euler
  double rtol = 1e-6;
  double atol = 1e-8;
  double max_step = 0.0;      // 0: no limit
  double initial_step = 0.0;  // 0: the solver chooses
  long max_steps = 0;  // internal steps allowed in the whole run (CVODE methods); 0: automatic
  double dt = 1e-4;           // fixed-step methods

  bool is_fixed_step() const { return method == "rk4" || method == "euler"; }
  nlohmann::json to_json() const;
};

struct SimulationSettings {
  double t_start = 0.0;
  double t_final = 10.0;
  double output_interval = 0.0;  // 0: (t_final - t_start) / 1000
  // A run whose state leaves [-state_limit, state_limit] is stopped as diverging (checked
  // at every output time): an unstable loop fails fast instead of crawling on tiny steps.
  double state_limit = 1e10;
  // Zeno guard: more than zeno_events state events within zeno_window seconds stop the run.
  long zeno_events = 200;
  double zeno_window = 1e-6;
  SolverSettings solver;

  // max_steps, or when it is 0 (the default) 1e5 per second of simulated time, at least 5e5:
  // generous for smooth runs of any length (figure 5 takes 460 per second with BDF), and a
  // run whose steps collapse (an unhandled switch chattering) stops in seconds.
  long effective_max_steps() const {
    if (solver.max_steps > 0) return solver.max_steps;
    const double automatic = 1e5 * (t_final - t_start);
    return automatic > 5e5 ? (automatic < 4e18 ? static_cast<long>(automatic) : 4'000'000'000'000'000'000L) : 500'000L;
  }
  double effective_output_interval() const {
    return output_interval > 0 ? output_interval : (t_final - t_start) / 1000.0;
  }
};

inline constexpr const char* kSolverMethods[] = {"bdf", "adams", "rk4", "euler"};

// Reads the "simulation" object at `path` ("/simulation"), reporting every bad field.
SimulationSettings read_simulation_settings(const nlohmann::json& j, const std::string& path,
                                            Diagnostics& diags);
// The inverse: a "simulation" object that read_simulation_settings reads back to `s`
// (every setting written; the output interval as the one the run uses).
nlohmann::json simulation_settings_json(const SimulationSettings& s);
// Checks ranges and consistency (rtol > 0, t_final > t_start, ...). `path` prefixes the
// JSON paths ("/simulation"); `what` says where the values came from, for messages.
void check_simulation_settings(const SimulationSettings& s, const std::string& path,
                               Diagnostics& diags);

}  // namespace blocksim
