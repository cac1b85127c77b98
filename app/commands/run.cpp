// `blocksim run`: simulate a diagram into a results folder (signals, stats.json, plots).
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iomanip>
#include <sstream>
#include <unistd.h>

#include "app/commands.hpp"
#include "app/commands/command.hpp"
#include "app/commands/settings_overrides.hpp"
#include "app/draw.hpp"
#include "app/run_description_of.hpp"
#include "app/plot.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/loader/flattened_diagram.hpp"
#include "framework/loader/parse_diagram.hpp"
#include "framework/loader/plot_spec.hpp"
#include "framework/output/progress_sink.hpp"
#include "framework/output/results_folder.hpp"
#include "framework/output/run_description.hpp"
#include "framework/core/text_file.hpp"
#include "framework/solve/run_context.hpp"
#include "framework/solve/saved_state.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string summary_line(const SimulationResult& r) {
  std::ostringstream os;
  os << (r.complete ? "complete" : "INCOMPLETE") << ", t = " << r.t_reached << ", steps = " << r.stats.steps
     << ", rhs evals = " << r.rhs_evals << ", jac evals = " << r.stats.jac_evals << ", wall = " << std::setprecision(3)
     << r.wall_time << " s";
  return os.str();
}

// The saved state of a results folder (its final_state.json) or of a file, for diagram d.
SavedState read_state_file(const std::string& given, const char* option, const CompiledDiagram& d) {
  std::error_code ec;
  const fs::path file = fs::is_directory(given, ec) ? fs::path(given) / "final_state.json" : fs::path(given);
  std::string text;
  Diagnostics rd;
  if (!read_text_file(file.string(), text, rd, "saved state"))
    throw InputError(std::string(option) + " " + given + ": " + rd.items().front().message);
  Diagnostics diags;
  SavedState s;
  if (read_saved_state(text, d, s, diags) && std::string(option) == "--continue" && !s.complete)
    diags.error("/complete", "the run it was saved from did not complete (it stopped at t = " + fmt_number(s.t) +
                                 "): continue from a complete run, or start from it with --initial-state");
  if (!diags.empty()) throw InputError(file.string(), diags);
  return s;
}

class RunCommand final : public Command {
 public:
  CLI::App* add_to(CLI::App& app) override {
    CLI::App* sub = app.add_subcommand("run", "simulate a diagram, write its signals (CSV, HDF5, MAT) and stats.json");
    sub->add_option("diagram", file_, "diagram JSON file")->required();
    sub->add_option("--out,-o", out_dir_, "results folder (default results/<diagram file name without .json>)");
    sub->add_option("--format,-f", formats_,
                    "result files: csv (signals.csv), hdf5 (signals.h5), mat (signals.mat); several with commas "
                    "(default: the diagram's output.format, else csv)")
        ->delimiter(',')
        ->allow_extra_args(false);
    sub->add_option(
           "--log", logs_,
           "log this signal instead of the diagram's list (repeatable); SIGNAL:K logs it every K-th output time")
        ->allow_extra_args(false);
    sub->add_option("--compression", compression_,
                    "HDF5 compression: none (default), gzip (shuffle + deflate, level 1) or gzip:N (N = 1..9)");
    sub->add_option("--every", every_, "log every K-th output time (signals without their own K; events always)");
    sub->add_flag("--quiet,-q", quiet_, "print nothing on success (and no progress line unless --progress)");
    sub->add_flag("--progress", progress_, "show the progress line even when stderr is not a terminal");
    sub->add_flag("--plot", plot_, "also draw the diagram's plots (PNG, needs gnuplot; writes signals.csv too)");
    sub->add_option("--initial-state", initial_state_,
                    "start from a saved state: a results folder (its final_state.json) or such a file; the "
                    "diagram's t_start stays");
    sub->add_option("--continue", continue_,
                    "continue the run whose results folder this is: start at its final state and time, up to "
                    "--t-final (the results go to --out, not into that folder)");
    overrides_.add_to(*sub);
    return sub;
  }

  int execute(CommandContext& ctx) override {
    const BlockRegistry& registry = ctx.registry;
    LoadOptions& load_options = ctx.load;
    const StopToken& stop = ctx.stop;
    std::ostream& out = ctx.out;
    std::ostream& err = ctx.err;
    const std::vector<std::string>& plugins = ctx.plugins;
    // --log and --every replace the diagram's log list and output.every.
    if (!logs_.empty()) {
      std::vector<LogSpec> logs;
      for (const std::string& e : logs_) logs.push_back(parse_log_entry(e, "--log"));
      load_options.log = logs;
    }
    if (every_) {
      Diagnostics ed;
      int k = 0;
      if (!read_every(json::parse(*every_, nullptr, false), JsonPath::raw("--every"), k, ed))
        throw InputError("--every: expected a whole number from 1 to 1e9, got \"" + *every_ + "\"");
      load_options.log_every = k;
    }
    LoadedDiagram d = load_diagram(file_, registry, load_options);
    SimulationSettings settings = d.spec.simulation;
    Diagnostics diags;
    overrides_.apply(settings, diags);
    // With --log the diagram's plots may name signals not logged now: that matters only
    // when they are drawn.
    if (logs_.empty() || plot_)
      check_plot_signals(d.spec.plots, d.diagram->logged_columns(), JsonPath() / "plots", diags);
    if (!diags.empty()) throw InputError(file_, diags);
    if (out_dir_.empty()) out_dir_ = (fs::path("results") / fs::path(file_).stem()).string();
    if (initial_state_ && continue_) throw InputError("--initial-state and --continue: give one (--continue is both)");
    if (const std::optional<std::string>& from = continue_ ? continue_ : initial_state_) {
      const char* option = continue_ ? "--continue" : "--initial-state";
      auto start = std::make_shared<SavedState>(read_state_file(*from, option, *d.diagram));
      if (continue_) {
        if (!d.diagram->history_blocks().empty())
          throw InputError("--continue: block \"" + d.diagram->block_name(d.diagram->history_blocks().front()) +
                           "\" is a transport delay, whose input's past a saved state does not hold: the continued "
                           "run would start it from its initial value (run the whole span in one go, or start "
                           "fresh from the state with --initial-state)");
        std::error_code ec;
        if (fs::equivalent(*continue_, out_dir_, ec))
          throw InputError("--continue " + *continue_ +
                           ": the continued run would replace the results it continues; "
                           "give it another --out");
        if (overrides_.t_start) throw InputError("--continue starts at the saved state's time: drop --t-start");
        if (!overrides_.t_final)
          throw InputError("--continue needs --t-final: where the continued run ends (it starts at t = " +
                           fmt_number(start->t) + ")");
        if (!(*overrides_.t_final > start->t))
          throw InputError("--t-final " + fmt_number(*overrides_.t_final) +
                           " is not after the saved state's t = " + fmt_number(start->t));
        settings.t_start = start->t;
        settings.output_times.clear();
      }
      settings.start = std::move(start);
    }
    {  // A results folder that cannot be one is bad input: found now, not after the run.
      std::error_code ec;
      if (fs::exists(out_dir_, ec) && !fs::is_directory(out_dir_, ec))
        throw InputError("--out: " + out_dir_ + " exists and is not a folder");
    }
    RunDescription desc = describe_run(d, file_, settings, plugins, formats_, compression_);
    if (plot_ && std::find(desc.formats.begin(), desc.formats.end(), "csv") == desc.formats.end())
      desc.formats.insert(desc.formats.begin(), "csv");

    ResultsFolder folder(out_dir_, desc);
    // The progress_ line: on a terminal after a second; from the start with --progress_.
    ProgressSink progress_line(err, progress_ ? 0.0 : 1.0);
    const bool show_progress = progress_ || (!quiet_ && ::isatty(STDERR_FILENO));
    SimulationResult r = simulate(*d.diagram, settings, folder.sink(show_progress ? &progress_line : nullptr), stop);
    std::string files;
    for (const auto& f : folder.finish(r)) files += (files.empty() ? "" : ", ") + f;
    if (!r.complete) {
      err << "blocksim run: " << file_ << ": simulation failed: " << r.failure << "\n";
      // A failed write says itself what its file keeps; the files may differ in their rows.
      const bool write_failed = r.failure.rfind("cannot write results", 0) == 0;
      err << "blocksim run: kept " << (write_failed ? std::string() : std::to_string(r.rows()) + " rows ")
          << "up to t = " << r.t_reached << " in " << out_dir_ << " (" << (files.empty() ? "no results file" : files)
          << "; stats.json says \"complete\": false)\n";
      return kExitSimulationFailed;
    }
    if (!quiet_) out << d.spec.name << ": " << summary_line(r) << "; wrote " << out_dir_ << " (" << files << ")\n";
    if (plot_) {
      try {
        // A diagram without "plots" gets one panel per logged port (signals.png).
        const json plots = d.spec.plots.empty() ? default_plots(d.diagram->logged_columns()) : d.spec.plots;
        auto figures = make_plots(plots, {{out_dir_, ""}}, out_dir_);
        for (const auto& f : figures) folder.add_file(fs::path(f).filename().string());
        folder.add_file("plots.gp");
        if (!quiet_)
          out << "plots: " << figures.size() << " figure(s) in " << out_dir_
              << (d.spec.plots.empty() ? " (the diagram has no \"plots\": every logged signal, by port)" : "") << "\n";
        // The diagram's drawing beside its plots (the loop that made them).
        folder.add_file("diagram.svg");
        write_drawing(diagram_dot(drawing_of(d.spec, registry)), fs::path(out_dir_) / "diagram.svg");
        if (!quiet_) out << "drawing: " << (fs::path(out_dir_) / "diagram.svg").string() << "\n";
      } catch (const std::exception& e) {
        err << "blocksim run: plotting failed: " << e.what() << "\n";
        return kExitSimulationFailed;
      }
    }
    return kExitOk;
  }

 private:
  std::string file_, out_dir_;
  std::optional<std::string> initial_state_, continue_;
  bool quiet_ = false, plot_ = false, progress_ = false;
  std::vector<std::string> formats_, logs_;
  std::optional<std::string> every_, compression_;
  SettingsOverrides overrides_;
};

}  // namespace

std::unique_ptr<Command> make_run_command() { return std::make_unique<RunCommand>(); }

}  // namespace blocksim
