// The options that replace a diagram's "simulation" settings on the command line (--solver,
// --rtol, --t-final, ...), shared by run, compare, stiffness, check-jacobian and linearize.
#pragma once

#include <optional>
#include <string>

namespace CLI {
class App;
}

namespace blocksim {

class Diagnostics;
struct SimulationSettings;

struct SettingsOverrides {
  std::optional<std::string> solver, jacobian, linear_solver;
  std::optional<double> rtol, atol, t_start, t_final, dt, max_step, initial_step, output_interval, state_limit;
  std::optional<std::string> max_steps_text;  // parsed in apply(): CLI11 would clamp out-of-range values

  // Declares the options on a subcommand.
  void add_to(CLI::App& app);
  // Applies the options given to `s` and checks the result; a problem with a value from the
  // command line is reported at "--option", one from the diagram at its JSON path.
  void apply(SimulationSettings& s, Diagnostics& diags) const;
  // `diagram`'s settings with the options applied; a problem is an InputError naming `file`.
  SimulationSettings applied_to(const SimulationSettings& diagram, const std::string& file) const;
};

}  // namespace blocksim
