// `blocksim check`: load and validate diagrams (or subsystem files), listing every problem.
#include <CLI/CLI.hpp>

#include "app/commands.hpp"
#include "app/commands/block_types.hpp"
#include "app/commands/command.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/loader/plot_spec.hpp"
#include "framework/solve/compiled_diagram.hpp"
#include "framework/solve/run_context.hpp"
#include "framework/solve/sample_times.hpp"

namespace blocksim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

class CheckCommand final : public Command {
 public:
  CLI::App* add_to(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand("check", "validate diagrams, listing every problem found");
    sub->add_option("diagrams", files_, "diagram JSON files")->required();
    return sub;
  }

  int execute(CommandContext& ctx) override {
    const BlockRegistry& registry = ctx.registry;
    LoadOptions& load_options = ctx.load;
    std::ostream& out = ctx.out;
    std::ostream& err = ctx.err;
    int rc = kExitOk;
    for (const auto& f : files_) {
      try {
        LoadOptions lo = load_options;
        lo.as_subsystem = true;  // a file with an "interface" is checked as a subsystem
        LoadedDiagram d = load_diagram(f, registry, lo);
        if (d.spec.as_subsystem) {
          const json desc = describe_subsystem(drawing_of(d.spec, registry), registry);
          auto ports = [](const json& list) {
            std::string s;
            for (const auto& p : list)
              s += (s.empty() ? "" : ", ") + p["name"].get<std::string>() + "[" + std::to_string(p["size"].get<int>()) +
                   "]";
            return s.empty() ? std::string("none") : s;
          };
          out << f << ": ok as a subsystem (" << d.spec.blocks.size() << " blocks, " << desc["states"].get<int>()
              << " states; inputs " << ports(desc["inputs"]) << "; outputs " << ports(desc["outputs"]) << "; "
              << desc["params"].size() << " exposed parameters; `blocksim blocks " << f << "` describes them)\n";
          continue;
        }
        Diagnostics pd;
        check_plot_signals(d.spec.plots, d.diagram->logged_columns(), JsonPath() / "plots", pd);
        if (!pd.empty()) throw InputError(f, pd);
        out << f << ": ok (" << d.diagram->num_blocks() << " blocks, " << d.diagram->size() << " states, "
            << d.diagram->logged_width() << " logged signals)\n";
        // Sample times, as text (Simulink shows them as colours): a line per block once
        // any block is discrete.
        std::vector<std::string> rates;
        bool any_discrete = false;
        const std::vector<BlockRate> rate = block_rates(d.diagram->wiring());
        for (int b = 0; b < d.diagram->num_blocks(); ++b) {
          any_discrete = any_discrete || rate[static_cast<std::size_t>(b)].kind == BlockRate::discrete;
          rates.push_back("  " + d.diagram->block_name(b) + ": " + rate[static_cast<std::size_t>(b)].describe());
        }
        if (any_discrete) {
          out << "sample times [Ts, offset] (s):\n";
          for (const auto& line : rates) out << line << "\n";
        }
      } catch (const InputError& e) {
        err << e.what();
        err << f << ": " << e.diagnostics().size() << " problem(s)\n";
        rc = kExitBadInput;
      }
    }
    return rc;
  }

 private:
  std::vector<std::string> files_;
};

}  // namespace

std::unique_ptr<Command> make_check_command() { return std::make_unique<CheckCommand>(); }

}  // namespace blocksim
