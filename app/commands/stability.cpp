// `blocksim stability`: the paper's Lyapunov checks on a diagram's gains.
#include <CLI/CLI.hpp>

#include "app/commands.hpp"
#include "app/commands/command.hpp"
#include "framework/analysis/stability.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/run_context.hpp"

namespace blocksim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

class StabilityCommand final : public Command {
 public:
  CLI::App* add_to(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand("stability",
                                       "the paper's Lyapunov checks on the diagram's gains: (39) for estimator "
                                       "(45), the composite system (63)-(69) of law and observer");
    sub->add_option("diagram", file_, "diagram JSON file")->required();
    sub->add_option("--q", q_, "Q = q I in (64) (default 1)")->check(CLI::PositiveNumber);
    sub->add_flag("--json", json_, "machine-readable output");
    sub->add_option("--times", times_,
                    "times at which gamma = |delta| / |e_obs| is measured on the run (default: ten, "
                    "evenly spaced up to t_final)")
        ->allow_extra_args(true);
    sub->add_flag("--no-run", no_run_, "only the matrix checks: do not run the diagram to measure gamma");
    return sub;
  }

  int execute(CommandContext& ctx) override {
    const BlockRegistry& registry = ctx.registry;
    LoadOptions& load_options = ctx.load;
    std::ostream& out = ctx.out;
    LoadedDiagram d = load_diagram(file_, registry, load_options);
    const SimulationSettings& settings = d.spec.simulation;
    std::vector<double> times = times_;
    if (times.empty() && !no_run_)
      for (int k = 1; k <= 10; ++k)
        times.push_back(settings.t_start + (settings.t_final - settings.t_start) * k / 10.0);
    for (double t : times)
      if (!(t > settings.t_start && t <= settings.t_final))
        throw InputError("--times: " + fmt_number(t) + " is outside (t_start, t_final] = (" +
                         fmt_number(settings.t_start) + ", " + fmt_number(settings.t_final) + "]");
    const StabilityReport rep =
        no_run_ ? stability_report(*d.diagram, q_) : stability_report(*d.diagram, q_, settings, times);
    out << (json_ ? rep.to_json().dump(2) + "\n" : rep.to_text());
    return kExitOk;
  }

 private:
  std::string file_;
  double q_ = 1.0;
  bool json_ = false;
  std::vector<double> times_;
  bool no_run_ = false;
};

}  // namespace

std::unique_ptr<Command> make_stability_command() { return std::make_unique<StabilityCommand>(); }

}  // namespace blocksim
