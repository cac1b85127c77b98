// `blocksim stiffness`: the closed loop's eigenvalues along a reference run.
#include <CLI/CLI.hpp>

#include "app/commands.hpp"
#include "app/commands/command.hpp"
#include "app/run_description_of.hpp"
#include "app/commands/settings_overrides.hpp"
#include "framework/analysis/comparison.hpp"
#include "framework/analysis/stiffness.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/run_context.hpp"

namespace blocksim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

class StiffnessCommand final : public Command {
 public:
  CLI::App* add_to(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand("stiffness", "eigenvalues of the closed loop's Jacobian along a reference run");
    sub->add_option("diagram", file_, "diagram JSON file")->required();
    sub->add_option("--times", times_, "analysis times (default: 2, 25, 50, 75 and 100 % of the run)");
    sub->add_option("--reference", ref_, "solver configuration of the reference run")->capture_default_str();
    sub->add_flag("--json", json_, "machine-readable output");
    overrides_.add_to(*sub);
    return sub;
  }

  int execute(CommandContext& ctx) override {
    const BlockRegistry& registry = ctx.registry;
    LoadOptions& load_options = ctx.load;
    std::ostream& out = ctx.out;
    LoadedDiagram d = load_diagram(file_, registry, load_options);
    const SimulationSettings settings = overrides_.applied_to(d.spec.simulation, file_);
    const SolverConfig ref = parse_solver_config(ref_, settings, "--reference");
    SimulationSettings rs = settings;
    rs.solver = ref.settings;
    const auto times = times_.empty() ? default_stiffness_times(settings) : times_;
    for (double t : times)
      if (!(t > settings.t_start && t <= settings.t_final))
        throw InputError("--times: " + fmt_number(t) + " is outside (t_start, t_final]");
    const StiffnessReport rep = stiffness_report(*d.diagram, rs, times);
    out << (json_ ? rep.to_json().dump(2) + "\n" : rep.to_text());
    return rep.failure.empty() ? kExitOk : kExitSimulationFailed;
  }

 private:
  std::string file_, ref_ = kStiffnessReference;
  std::vector<double> times_;
  bool json_ = false;
  SettingsOverrides overrides_;
};

}  // namespace

std::unique_ptr<Command> make_stiffness_command() { return std::make_unique<StiffnessCommand>(); }

}  // namespace blocksim
