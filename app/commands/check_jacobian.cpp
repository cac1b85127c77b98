// `blocksim check-jacobian`: the assembled Jacobian against central differences along a run.
#include <CLI/CLI.hpp>

#include <cstdio>

#include "app/commands.hpp"
#include "app/commands/command.hpp"
#include "app/commands/settings_overrides.hpp"
#include "framework/analysis/jacobian_check.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/jacobian.hpp"
#include "framework/solve/run_context.hpp"

namespace blocksim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

class CheckJacobianCommand final : public Command {
 public:
  CLI::App* add_to(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand("check-jacobian",
                                       "compare the Jacobian blocksim assembles from the blocks' partial "
                                       "derivatives with central differences, at points along a run");
    sub->add_option("diagram", file_, "diagram JSON file")->required();
    sub->add_option("--points", points_, "instants along the run, t_start and t_final included")
        ->capture_default_str()
        ->check(CLI::Range(1, 1000));
    sub->add_option("--top", top_, "worst entries to list")->capture_default_str()->check(CLI::Range(1, 10000));
    sub->add_option("--tolerance", tol_,
                    "largest error accepted (relative to the largest entry of its row); above it the exit status is 1")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    sub->add_flag("--json", json_, "machine-readable output");
    overrides_.add_to(*sub);
    return sub;
  }

  int execute(CommandContext& ctx) override {
    const BlockRegistry& registry = ctx.registry;
    LoadOptions& load_options = ctx.load;
    std::ostream& out = ctx.out;
    std::ostream& err = ctx.err;
    LoadedDiagram d = load_diagram(file_, registry, load_options);
    const SimulationSettings settings = overrides_.applied_to(d.spec.simulation, file_);
    const CompiledDiagram& cd = *d.diagram;
    std::vector<JacobianComparison> points;
    std::vector<int> differenced;
    try {
      RunContext probe(cd);
      if (cd.size() > 0) differenced = probe.jacobian_assembler().differenced_blocks();
      points = check_jacobian_along_run(cd, settings, points_, top_);
    } catch (const SimulationError& e) {
      err << "blocksim check-jacobian: " << file_ << ": " << e.what() << "\n";
      return kExitSimulationFailed;
    }
    double worst = 0;
    long outside = 0;
    for (const auto& p : points) worst = std::max(worst, p.max_error), outside += p.outside_pattern;
    const bool ok = worst <= tol_ && outside == 0;
    std::vector<std::string> diff_names;
    for (int b : differenced) diff_names.push_back(cd.block_name(b) + " (" + cd.block_type(b) + ")");
    if (json_) {
      json j = {{"diagram", cd.name()},
                {"states", cd.size()},
                {"tolerance", tol_},
                {"max_error", worst},
                {"ok", ok},
                {"differenced_blocks", diff_names},
                {"points", json::array()}};
      for (const auto& p : points) j["points"].push_back(to_json(p, cd));
      out << j.dump(2) << "\n";
    } else {
      const long nnz = points.empty() ? 0 : points.front().nnz;
      out << "check-jacobian " << cd.name() << ": " << cd.size() << " states, " << nnz << " entries in the pattern ("
          << short_number(cd.size() ? 100.0 * static_cast<double>(nnz) / (static_cast<double>(cd.size()) * cd.size())
                                    : 0.0)
          << " % of a dense matrix)\n";
      out << "blocks differenced on their own states and inputs (no partial derivatives of their own): "
          << (diff_names.empty() ? std::string("none") : "");
      for (std::size_t i = 0; i < diff_names.size(); ++i) out << (i ? ", " : "") << diff_names[i];
      out << "\n\n";
      for (const auto& p : points) {
        out << "t = " << fmt_number(p.t) << ": max error " << short_number(p.max_error) << " over " << p.columns_checked
            << " columns";
        if (p.outside_pattern) out << ", " << p.outside_pattern << " nonzero entries OUTSIDE the assembled pattern";
        out << "\n";
        for (const auto& e : p.worst) {
          if (e.error < 1e-14) break;
          out << "    " << short_number(e.error) << "  d(" << cd.describe_state(e.row) << ")' / d("
              << cd.describe_state(e.col) << "): assembled " << fmt_number(e.assembled) << ", differenced "
              << fmt_number(e.differenced) << "\n";
        }
      }
      out << (ok ? "ok" : "FAILED") << ": largest error " << short_number(worst) << (ok ? " <= " : " > ")
          << "tolerance " << fmt_number(tol_) << (outside ? " (and entries outside the pattern)" : "") << "\n";
    }
    return ok ? kExitOk : kExitSimulationFailed;
  }

 private:
  std::string file_;
  int points_ = 5, top_ = 10;
  double tol_ = 1e-5;
  bool json_ = false;
  SettingsOverrides overrides_;
};

}  // namespace

std::unique_ptr<Command> make_check_jacobian_command() { return std::make_unique<CheckJacobianCommand>(); }

}  // namespace blocksim
