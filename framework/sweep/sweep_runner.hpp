// Running a sweep (sweep_spec.hpp) on every core, writing one summary row per run.
//
// The results folder of a sweep:
//   summary.csv   one row per finished run, sorted by run index: run, the axis values,
//                 success (1/0), failure (why it failed, "" when it did not), t_reached,
//                 steps, rhs_evals, events, then the metrics. Rows are appended as runs
//                 finish (so an interrupted or killed sweep keeps them) and the file is
//                 rewritten sorted at the end. It holds nothing that depends on the machine,
//                 --jobs or shards: the same sweep gives the same bytes.
//   summary.h5    the same columns as HDF5 datasets (a "/" in a name becomes "|"), written
//                 at the end
//   timings.csv   run, wall_time_s (the part that is not reproducible)
//   sweep.json    the spec as run, the diagram and its SHA-256, the shard, the totals, and
//                 "complete" (false while it runs and after an interruption)
//   runs/NNNNNN/  each run's results folder, with "keep": "signals"
//
// A failed run (bad values for the diagram, a solver failure) is a row with its reason; it
// never stops the sweep. A stop request (SIGINT) ends the runs under way, which are not
// recorded, and keeps every finished row; `resume` skips the runs already in summary.csv.
// A shard (index K of N) runs the runs i with i % N == K; merge_sweeps() joins the shards'
// folders into the summary a single sweep would have written.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "framework/loader/diagram_spec.hpp"
#include "framework/core/registry.hpp"
#include "framework/solve/run_context.hpp"
#include "framework/sweep/sweep_spec.hpp"

namespace blocksim {

struct SweepProgress {
  long done = 0, failed = 0, total = 0;  // this process's runs (resumed ones count as done)
  double wall = 0;                       // seconds since the sweep started
};

struct SweepOptions {
  std::string diagram;        // the diagram file
  LoadOptions load;           // include paths; `set`: --set values, after the spec's "set"
  std::filesystem::path out;  // the sweep's folder
  int jobs = 1;
  long shard_index = 0, shard_count = 1;
  bool resume = false;
  StopToken stop;
  std::function<void(const SweepProgress&)> progress;  // after each run, from one thread at a time
  // Problems of the spec already found (reading it, check_sweep_spec): reported together
  // with those only the diagram shows (metric signals, axis names), all at once.
  Diagnostics problems;
};

struct SweepOutcome {
  long runs_total = 0;        // of the whole sweep
  long runs_selected = 0;     // of this shard
  long resumed = 0;           // already in summary.csv (resume)
  long done = 0, failed = 0;  // finished here (failed: rows with success = 0)
  bool complete = false;      // every run of the shard has its row
  double wall = 0;
  std::vector<std::string> columns;  // of summary.csv
  int jobs = 0;                      // threads the sweep asked for (--jobs, at most one per run)
  int jobs_started = 0;              // threads that ran runs (fewer when the system refused some)
};

// Checks that the spec's names resolve and its metrics' signals exist, then runs it.
// Throws InputError (a bad spec, a diagram that does not load) or OutputError (the folder).
SweepOutcome run_sweep(const SweepSpec& spec, const BlockRegistry& registry, const SweepOptions& options);

// Joins shard folders (each made with --shard K/N of one sweep, all of them) into `out`:
// summary.csv (byte-identical to a single sweep's), summary.h5, timings.csv, sweep.json.
// Throws InputError when the folders are not the complete shards of one sweep.
SweepOutcome merge_sweeps(const std::vector<std::filesystem::path>& shards, const std::filesystem::path& out);

// A summary.csv read back: its columns and its rows' fields (text, as written).
struct SummaryTable {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
  int column(const std::string& name) const;  // -1 when absent
};
SummaryTable read_summary_table(const std::filesystem::path& csv);

// "K/N" (0 <= K < N) or "slurm" (SLURM_ARRAY_TASK_ID minus SLURM_ARRAY_TASK_MIN, of
// SLURM_ARRAY_TASK_COUNT); throws InputError.
std::pair<long, long> parse_shard(const std::string& text);

}  // namespace blocksim
