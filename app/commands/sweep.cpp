// `blocksim sweep` and `blocksim sweep-merge`: the options and what they do (the sweep
// itself is framework/sweep/).
#include <CLI/CLI.hpp>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <thread>

#include "app/commands.hpp"
#include "app/commands/command.hpp"
#include "app/plot.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/loader/diagram_spec.hpp"
#include "framework/solve/result_sink.hpp"
#include "framework/core/registry.hpp"
#include "framework/solve/run_context.hpp"
#include "framework/sweep/sweep_runner.hpp"

namespace blocksim {

namespace fs = std::filesystem;

namespace {

// The CPUs this process may run on: its affinity mask (what a Slurm job, taskset or a
// container's cpuset grants), and no more than a Slurm task's SLURM_CPUS_PER_TASK.
int cpus_available() {
  int n = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) n = std::max(1, CPU_COUNT(&set));
  if (const char* s = std::getenv("SLURM_CPUS_PER_TASK")) {
    char* end = nullptr;
    const long v = std::strtol(s, &end, 10);
    if (end != s && *end == '\0' && v > 0 && v < n) n = static_cast<int>(v);
  }
  return n;
}

std::string eta_text(double s) {
  std::ostringstream o;
  if (s >= 3600)
    o << static_cast<long>(s / 3600) << " h " << static_cast<long>(std::fmod(s, 3600) / 60) << " min";
  else if (s >= 60)
    o << static_cast<long>(s / 60) << " min " << static_cast<long>(std::fmod(s, 60)) << " s";
  else
    o << std::fixed << std::setprecision(s < 10 ? 1 : 0) << s << " s";
  return o.str();
}

class SweepCommand final : public Command {
 public:
  CLI::App* add_to(CLI::App& app) override {
    CLI::App* sweep =
        app.add_subcommand("sweep",
                           "run a diagram over a grid and/or random values of its parameters, one summary row "
                           "per run (metrics, success, steps), on every core or as shards of a cluster job");
    sweep->add_option("diagram", diagram_, "diagram JSON file (default: the spec's \"diagram\")");
    sweep->add_option("--spec", spec_file_,
                      "sweep spec JSON file: grid and random axes, samples, seed, metrics, keep (README, "
                      "\"Sweeps and Monte Carlo\")");
    sweep
        ->add_option(
            "--grid", grid_,
            "a grid axis NAME=V1,V2,... or NAME=FROM:TO:NUM, or texts NAME=bdf,adams (repeatable; NAME as for --set)")
        ->allow_extra_args(false);
    sweep
        ->add_option(
            "--random", random_,
            "a random axis NAME=uniform:LOW:HIGH, NAME=normal:MEAN:STD or NAME=lognormal:MU:SIGMA (repeatable)")
        ->allow_extra_args(false);
    sweep
        ->add_option("--metric", metrics_,
                     "a summary column NAME=KIND:SIGNAL[,window=FROM:TO][,time=T][,band=B][,target=X]; KIND: "
                     "max_abs, max, min, mean, rms, at, final, settling_time (repeatable; added to the spec's)")
        ->allow_extra_args(false);
    sweep->add_option("--samples", samples_, "runs per grid point (random axes need it)")
        ->check(CLI::Range(1L, kMaxSweepRuns));
    sweep->add_option("--seed", seed_, "seed of the random axes (run i draws from a stream of (seed, i): default 0)")
        ->check(CLI::Range(0.0, 18446744073709551615.0));  // "-1" would wrap to 2^64 - 1
    sweep
        ->add_option("--keep", keep_, "summary (default: one row per run) or signals (also every run's results folder)")
        ->check(CLI::IsMember({"summary", "signals"}));
    sweep->add_option("--format,-f", formats_, "with --keep signals: the runs' files, csv, hdf5, mat (commas)")
        ->delimiter(',')
        ->check(CLI::IsMember({"csv", "hdf5", "mat"}));
    sweep
        ->add_option("--jobs,-j", jobs_,
                     "runs at once (default: the CPUs the process may use: its affinity, a Slurm task's "
                     "SLURM_CPUS_PER_TASK)")
        ->check(CLI::Range(0, 1024));
    sweep->add_option("--out,-o", out_, "the sweep's folder (default results/sweep-<diagram name>)");
    sweep->add_option("--shard", shard_,
                      "K/N: run only runs i with i % N == K (0 <= K < N); slurm: K and N from the job "
                      "array's SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT");
    sweep->add_flag("--resume", resume_, "keep the rows already in the folder's summary.csv and run only the others");
    sweep->add_flag("--quiet,-q", quiet_, "print nothing on success (no progress line unless --progress)");
    sweep->add_flag("--progress", progress_, "show the progress line even when stderr is not a terminal");
    sweep->add_flag("--plot", plot_,
                    "also draw the metrics against the grid axes and histograms for random axes (gnuplot)");
    return sweep;
  }

  int execute(CommandContext& ctx) override {
    const BlockRegistry& registry = ctx.registry;
    const LoadOptions& load = ctx.load;
    const StopToken& stop = ctx.stop;
    std::ostream& out = ctx.out;
    std::ostream& err = ctx.err;
    SweepSpec spec;
    // The spec's problems are gathered and reported with those the diagram shows, all at
    // once; a spec that is not even a JSON object stops here.
    Diagnostics problems;
    if (!spec_file_.empty()) {
      spec = read_sweep_spec(spec_file_, problems);
      if (!problems.empty() && problems.items().front().path.empty()) throw InputError(spec_file_, problems);
    }
    for (const auto& g : grid_) spec.grid.push_back(parse_grid_option(g));
    for (const auto& r : random_) spec.random.push_back(parse_random_option(r));
    for (const auto& m : metrics_) spec.metrics.push_back(parse_metric_option(m));
    if (samples_) {
      spec.samples = *samples_;
      spec.samples_given = true;
    }
    if (seed_) spec.seed = *seed_;
    if (keep_) spec.keep_signals = *keep_ == "signals";
    if (!formats_.empty()) {
      if (!spec.keep_signals) throw InputError("--format: the runs' files are written with --keep signals only");
      spec.formats = formats_;
    }
    check_sweep_spec(spec, problems);
    SweepOptions opt;
    opt.problems = problems;
    opt.diagram = diagram_;
    if (opt.diagram.empty()) {
      if (spec.diagram.empty() && !problems.empty())
        throw InputError(spec_file_.empty() ? "sweep" : spec_file_, problems);
      if (spec.diagram.empty()) throw InputError("sweep: give the diagram file (or \"diagram\" in the spec)");
      opt.diagram = (fs::path(spec.diagram).is_absolute() ? fs::path(spec.diagram) : spec.dir / spec.diagram).string();
    }
    opt.load = load;
    opt.jobs = jobs_ > 0 ? jobs_ : cpus_available();
    if (!shard_.empty()) std::tie(opt.shard_index, opt.shard_count) = parse_shard(shard_);
    opt.out = out_.empty() ? fs::path("results") / ("sweep-" + fs::path(opt.diagram).stem().string()) : fs::path(out_);
    opt.resume = resume_;
    opt.stop = stop;
    const bool show = progress_ || (!quiet_ && ::isatty(STDERR_FILENO));
    double last_drawn = -1;
    std::size_t drawn = 0;
    if (show)
      opt.progress = [&](const SweepProgress& p) {
        if (p.done < p.total && p.wall - last_drawn < 0.2) return;
        last_drawn = p.wall;
        std::ostringstream line;
        const double rate = p.wall > 0 ? static_cast<double>(p.done) / p.wall : 0.0;
        line << "sweep: " << p.done << "/" << p.total << " runs, " << p.failed << " failed, " << std::setprecision(3)
             << rate << " runs/s";
        if (rate > 0 && p.done < p.total) line << ", ETA " << eta_text(static_cast<double>(p.total - p.done) / rate);
        std::string s = line.str();
        const std::size_t w = s.size();
        if (s.size() < drawn) s += std::string(drawn - s.size(), ' ');
        drawn = w;
        err << "\r" << s << std::flush;
      };
    const SweepOutcome o = run_sweep(spec, registry, opt);
    if (show && drawn) err << "\r" << std::string(drawn, ' ') << "\r" << std::flush;
    if (o.jobs_started < o.jobs)
      err << "blocksim sweep: only " << o.jobs_started << " of " << o.jobs
          << " job threads could be started (a memory or process limit?); the runs went on with those\n";
    const std::string shard = opt.shard_count > 1
                                  ? " (shard " + std::to_string(opt.shard_index) + "/" +
                                        std::to_string(opt.shard_count) + " of " + std::to_string(o.runs_total) + ")"
                                  : "";
    if (!o.complete) {
      err << "blocksim sweep: interrupted: " << (o.resumed + o.done) << " of " << o.runs_selected << " runs done"
          << shard << "; the rows so far are in " << (opt.out / "summary.csv").string()
          << " (`--resume` runs the rest)\n";
      return kExitSimulationFailed;
    }
    if (!quiet_) {
      out << "sweep: " << o.runs_selected << " runs" << shard << ", " << o.failed << " failed";
      if (o.resumed) out << " (" << o.resumed << " kept from before)";
      out << ", in " << std::setprecision(3) << o.wall << " s with " << (o.jobs_started > 0 ? o.jobs_started : opt.jobs)
          << " job(s); wrote " << opt.out.string() << " (summary.csv, summary.h5, timings.csv, sweep.json"
          << (spec.keep_signals ? ", runs/" : "") << ")\n";
    }
    if (plot_) {
      try {
        const auto figures = make_sweep_plots(opt.out, spec);
        if (!quiet_) out << "plots: " << figures.size() << " figure(s) in " << (opt.out / "plots").string() << "\n";
      } catch (const std::exception& e) {
        err << "blocksim sweep: plotting failed: " << e.what() << "\n";
        return kExitSimulationFailed;
      }
    }
    return kExitOk;
  }

 private:
  std::string diagram_, spec_file_, out_, shard_;
  int jobs_ = 0;
  bool resume_ = false, quiet_ = false, progress_ = false, plot_ = false;
  std::vector<std::string> grid_, random_, metrics_, formats_;
  std::optional<long> samples_;
  std::optional<std::uint64_t> seed_;
  std::optional<std::string> keep_;
};

class SweepMergeCommand final : public Command {
 public:
  CLI::App* add_to(CLI::App& app) override {
    CLI::App* merge = app.add_subcommand("sweep-merge",
                                         "join the folders of a sweep's shards (--shard K/N) into the summary one "
                                         "sweep would have written");
    merge->add_option("shards", merge_dirs_, "the shards' folders (all of them)")->required();
    merge->add_option("--out,-o", merge_out_, "the merged sweep's folder")->required();
    return merge;
  }

  bool takes_plugins() const override { return false; }
  bool takes_set() const override { return false; }

  int execute(CommandContext& ctx) override {
    std::ostream& out = ctx.out;
    std::vector<fs::path> dirs(merge_dirs_.begin(), merge_dirs_.end());
    const SweepOutcome o = merge_sweeps(dirs, merge_out_);
    out << "sweep-merge: " << o.runs_total << " runs (" << o.failed << " failed) from " << dirs.size()
        << " shards; wrote " << merge_out_ << " (summary.csv, summary.h5, timings.csv, sweep.json)\n";
    return kExitOk;
  }

 private:
  std::vector<std::string> merge_dirs_;
  std::string merge_out_;
};

}  // namespace

std::unique_ptr<Command> make_sweep_command() { return std::make_unique<SweepCommand>(); }
std::unique_ptr<Command> make_sweep_merge_command() { return std::make_unique<SweepMergeCommand>(); }

}  // namespace blocksim
