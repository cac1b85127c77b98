#include "app/commands/settings_overrides.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <limits>

#include "framework/analysis/comparison.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/solve/settings.hpp"

namespace blocksim {

void SettingsOverrides::add_to(CLI::App& app) {
  app.add_option("--solver", solver,
                 "bdf | adams | dirk | erk | rk4 | euler, optionally with options as compare takes them: "
                 "dirk:table=KVAERNO_4_2_3, erk:table=VERNER_8_5_6 (overrides the diagram)");
  app.add_option("--rtol", rtol, "relative tolerance (bdf, adams)");
  app.add_option("--atol", atol, "absolute tolerance (bdf, adams)");
  app.add_option("--t-start", t_start, "start time [s]");
  app.add_option("--t-final", t_final, "final time [s]");
  app.add_option("--dt", dt, "step size of rk4 and euler [s]");
  app.add_option("--max-step", max_step, "largest step bdf/adams may take [s] (0: no limit)");
  app.add_option("--initial-step", initial_step, "first step of bdf/adams [s] (0: automatic)");
  app.add_option(
      "--max-steps", max_steps_text,
      "internal CVODE steps allowed in the whole run (default 1e5 per simulated second, at least 5e5, at most 2e7)");
  app.add_option("--output-interval", output_interval, "time between logged rows [s]");
  app.add_option("--state-limit", state_limit, "stop as diverging when |state| exceeds this");
  app.add_option("--jacobian", jacobian,
                 "bdf's Jacobian: analytic (assembled from the blocks' partial derivatives; the default) | dq (CVODE "
                 "differences the whole system)");
  app.add_option("--linear-solver", linear_solver,
                 "bdf's linear solver: auto (KLU for large sparse diagrams; the default) | dense | klu");
}

void SettingsOverrides::apply(SimulationSettings& s, Diagnostics& diags) const {
  std::optional<long> max_steps;
  if (max_steps_text) {
    long v = 0;
    const char* b = max_steps_text->data();
    const char* e = b + max_steps_text->size();
    const auto [end, ec] = std::from_chars(b, e, v);
    if (ec == std::errc::result_out_of_range || (ec == std::errc() && end == e && v <= 0)) {
      diags.error("--max-steps", "max_steps must be a whole number from 1 to " +
                                     std::to_string(std::numeric_limits<long>::max()) + ", got " + *max_steps_text);
      return;
    }
    if (ec != std::errc() || end != e) {
      diags.error("--max-steps", "max_steps must be a whole number, got \"" + *max_steps_text + "\"");
      return;
    }
    max_steps = v;
  }
  if (t_start) s.t_start = *t_start;
  if (t_final) s.t_final = *t_final;
  if (solver) {
    // "dirk:table=KVAERNO_4_2_3", "bdf:rtol=1e-8": a configuration as compare takes it,
    // over the run's span.
    if (solver->find(':') != std::string::npos)
      s.solver = parse_solver_config(*solver, s, "--solver").settings;
    else
      s.solver.method = *solver;
  }
  if (rtol) s.solver.rtol = *rtol;
  if (atol) set_atol(s, *atol);
  if (dt) s.solver.dt = *dt;
  if (max_step) s.solver.max_step = *max_step;
  if (initial_step) s.solver.initial_step = *initial_step;
  if (output_interval) {
    s.output_interval = *output_interval;
    s.output_times.clear();  // the interval asked for replaces the diagram's instants
  }
  if (max_steps) s.solver.max_steps = *max_steps;
  if (state_limit) s.state_limit = *state_limit;
  if (jacobian) s.solver.jacobian = *jacobian;
  if (linear_solver) s.solver.linear_solver = *linear_solver;
  Diagnostics d;
  check_simulation_settings(s, "", d);
  for (const auto& item : d.items()) {
    // "/rtol" -> "--rtol" when it came from the command line, else keep the diagram path.
    std::string key = item.path.substr(1);
    std::replace(key.begin(), key.end(), '_', '-');
    const bool from_cli = (key == "solver" && solver) || (key == "rtol" && rtol) || (key == "atol" && atol) ||
                          (key == "t-final" && (t_final || t_start)) || (key == "t-start" && t_start) ||
                          (key == "dt" && dt) || (key == "max-step" && max_step) ||
                          (key == "initial-step" && initial_step) || (key == "output-interval" && output_interval) ||
                          (key == "max-steps" && max_steps) || (key == "state-limit" && state_limit) ||
                          (key == "jacobian" && jacobian) || (key == "linear-solver" && (linear_solver || jacobian));
    diags.error(from_cli ? "--" + key : "/simulation" + item.path, item.message);
  }
}

SimulationSettings SettingsOverrides::applied_to(const SimulationSettings& diagram, const std::string& file) const {
  SimulationSettings s = diagram;
  Diagnostics diags;
  apply(s, diags);
  if (!diags.empty()) throw InputError(file, diags);
  return s;
}

}  // namespace blocksim
