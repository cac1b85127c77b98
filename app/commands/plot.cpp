// `blocksim plot`: the plots of finished runs, overlaid.
#include <CLI/CLI.hpp>

#include <filesystem>

#include "app/commands.hpp"
#include "app/commands/command.hpp"
#include "app/plot.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/loader/parse_diagram.hpp"
#include "framework/solve/run_context.hpp"

namespace blocksim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

class PlotCommand final : public Command {
 public:
  CLI::App* add_to(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand("plot", "draw the plots of one or more finished runs (overlaid)");
    sub->add_option("dirs", dirs_, "results folders (each with signals.csv)")->required();
    sub->add_option("--labels", labels_, "legend label per folder (default: folder names)");
    sub->add_option("--out,-o", out_, "where the PNGs go (default: the first folder)");
    sub->add_option("--diagram", diagram_,
                    "take the \"plots\" section from this diagram (default: <first folder>/diagram.json)");
    return sub;
  }

  bool takes_plugins() const override { return false; }
  bool takes_set() const override { return false; }

  int execute(CommandContext& ctx) override {
    std::ostream& out = ctx.out;
    if (!labels_.empty() && labels_.size() != dirs_.size())
      throw InputError("--labels: give one label per folder (" + std::to_string(dirs_.size()) + " folders, " +
                       std::to_string(labels_.size()) + " labels)");
    std::vector<PlotRun> runs;
    for (std::size_t i = 0; i < dirs_.size(); ++i) {
      if (!fs::exists(fs::path(dirs_[i]) / "signals.csv"))
        throw InputError(dirs_[i] + ": no signals.csv here (run `blocksim run` first)");
      // A FIFO or a device there would block the header's read and gnuplot for ever.
      if (!fs::is_regular_file(fs::path(dirs_[i]) / "signals.csv"))
        throw InputError(dirs_[i] + "/signals.csv is not a regular file (a pipe, device or socket)");
      std::string label =
          labels_.empty() ? (dirs_.size() > 1 ? fs::path(dirs_[i]).filename().string() : "") : labels_[i];
      if (const std::string bad = describe_control_character(label); !bad.empty())
        throw InputError("--labels: label " + std::to_string(i + 1) + " contains " + bad +
                         " (control characters are not allowed in plot text)");
      runs.push_back({dirs_[i], label});
    }
    const std::string dfile = diagram_.empty() ? (fs::path(dirs_[0]) / "diagram.json").string() : diagram_;
    Diagnostics pd;
    DiagramSpec spec = read_diagram_file(dfile, pd);
    if (!pd.empty()) throw InputError(dfile, pd);
    // (read_diagram_file checked the plots section; make_plots checks the columns.) Without
    // one: a panel per port logged in the first run.
    const json plots = spec.plots.empty() ? default_plots(csv_columns(fs::path(dirs_[0]) / "signals.csv")) : spec.plots;
    const std::string dest = out_.empty() ? dirs_[0] : out_;
    auto figures = make_plots(plots, runs, dest);
    out << "plots: " << figures.size() << " figure(s) in " << dest << "\n";
    return kExitOk;
  }

 private:
  std::vector<std::string> dirs_, labels_;
  std::string out_, diagram_;
};

}  // namespace

std::unique_ptr<Command> make_plot_command() { return std::make_unique<PlotCommand>(); }

}  // namespace blocksim
