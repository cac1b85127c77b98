// `blocksim compare`: one diagram under several solver configurations against a reference run.
#include <CLI/CLI.hpp>

#include <filesystem>

#include "app/commands.hpp"
#include "app/commands/command.hpp"
#include "app/run_description_of.hpp"
#include "app/commands/settings_overrides.hpp"
#include "app/plot.hpp"
#include "framework/analysis/comparison.hpp"
#include "framework/analysis/stiffness.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/output/safe_files.hpp"
#include "framework/solve/discrete_block.hpp"
#include "framework/solve/run_context.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

class CompareCommand final : public Command {
 public:
  CLI::App* add_to(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand("compare", "run a diagram with several solvers and compare cost and accuracy");
    sub->add_option("diagram", file_, "diagram JSON file")->required();
    std::string solver_keys;
    for (const char* k : kSolverSettingKeys) solver_keys += std::string(solver_keys.empty() ? "" : ", ") + k;
    sub->add_option("--solvers", solvers_,
                    "configurations method[:key=value,...], e.g. bdf:rtol=1e-6 rk4:dt=1e-4 bdf:max_order=4 "
                    "(keys: the simulation settings " +
                        solver_keys + ")")
        ->required();
    reference_given_ = sub->add_option("--reference", ref_,
                                       "the reference configuration (a diagram with sample hits: rk4 at dt = the "
                                       "smallest Ts / 10 unless given)")
                           ->capture_default_str();
    sub->add_option("--out,-o", out_, "results folder (default results/compare-<diagram name>)");
    sub->add_option("--signals", signals_, "compare only these logged signals (prefixes: plant.y tracking_error.y)");
    sub->add_flag("--stiffness", stiffness_, "add the stiffness report (eigenvalues along the reference run)");
    sub->add_flag("--no-plots", no_plots_, "skip the PNG plots");
    sub->add_option("--inaccurate-above", inaccurate_,
                    "mark a run inaccurate when its largest error relative to the signal's size is above this")
        ->check(CLI::PositiveNumber)
        ->capture_default_str();
    overrides_.add_to(*sub);
    return sub;
  }

  int execute(CommandContext& ctx) override {
    const BlockRegistry& registry = ctx.registry;
    LoadOptions& load_options = ctx.load;
    const StopToken& stop = ctx.stop;
    std::ostream& out = ctx.out;
    std::ostream& err = ctx.err;
    const std::string& file = file_;
    LoadedDiagram d = load_diagram(file, registry, load_options);
    const SimulationSettings settings = overrides_.applied_to(d.spec.simulation, file);
    std::vector<SolverConfig> configs;
    for (const auto& s : solvers_) configs.push_back(parse_solver_config(s, settings));
    double ts = 0;
    if (reference_given_->count() == 0)
      if (const std::string r = sampled_reference(*d.diagram, settings, &ts); !r.empty()) {
        ref_ = r;
        out << "reference " << ref_ << ": the diagram has sample hits (every " << fmt_number(ts)
            << " s), where BDF restarts; --reference chooses another\n";
      }
    const SolverConfig ref = parse_solver_config(ref_, settings, "--reference");
    if (out_.empty()) out_ = (fs::path("results") / ("compare-" + fs::path(file).stem().string())).string();
    Comparison c = compare_solvers(
        *d.diagram, settings, ref, configs, signals_, stop,
        d.spec.reference.given() && d.spec.reference.t == settings.t_final ? &d.spec.reference : nullptr);
    c.inaccurate_above = inaccurate_;
    fs::create_directories(out_);
    nlohmann::json j = c.to_json();
    std::string md = c.to_markdown();
    if (stiffness_) {
      SimulationSettings rs = settings;
      rs.solver = ref.settings;
      const StiffnessReport rep = stiffness_report(*d.diagram, rs, default_stiffness_times(settings));
      j["stiffness"] = rep.to_json();
      md += "\n## Stiffness\n\n```\n" + rep.to_text() + "```\n";
    }
    write_file_atomically(fs::path(out_) / "compare.json", j.dump(2) + "\n");
    write_file_atomically(fs::path(out_) / "compare.md", md);
    write_file_atomically(fs::path(out_) / "compare.csv", c.to_csv());
    out << c.to_text();
    if (stiffness_)
      out << "stiffness: " << (j["stiffness"]["stiff"].get<bool>() ? "stiff" : "not stiff") << " (see compare.md)\n";
    if (!no_plots_) {
      try {
        make_comparison_plots(c, out_);
      } catch (const std::exception& e) {
        err << "blocksim compare: plotting failed: " << e.what() << "\n";
        return kExitSimulationFailed;
      }
    }
    out << "wrote " << out_ << "/compare.{md,csv,json}"
        << (no_plots_ ? "" : ", work_precision.png, error_over_time.png") << "\n";
    if (!c.reference.complete) {
      err << "blocksim compare: the reference run failed: " << c.reference.failure << "\n";
      return kExitSimulationFailed;
    }
    return kExitOk;
  }

 private:
  std::string file_, out_, ref_ = kCompareReference;
  std::vector<std::string> solvers_, signals_;
  bool stiffness_ = false, no_plots_ = false;
  double inaccurate_ = 0.1;
  SettingsOverrides overrides_;
  CLI::Option* reference_given_ = nullptr;
  std::string solver_keys_;
};

}  // namespace

std::unique_ptr<Command> make_compare_command() { return std::make_unique<CompareCommand>(); }

}  // namespace blocksim
