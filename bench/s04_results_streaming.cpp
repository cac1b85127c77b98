// Section 4: results that stream: logging to HDF5 against logging off and the hand-written
// loop storing its state, CSV formatting speed, whole `blocksim run` processes and their
// peak memory.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"

#include <fstream>
#include <limits>
#include <sstream>
#include <unistd.h>

#include "framework/output/csv_sink.hpp"
#include "framework/output/hdf5_sink.hpp"
#include "framework/solve/writer_thread.hpp"

namespace blocksim::bench {

namespace {

namespace fs = std::filesystem;

// (a) Figure 5 (as in section 1, with the shipped diagram's ten logged signals) on a
// 1 ms grid: to HDF5 (on the writer thread), logging off, and the hand-written loop that
// stores its state on the same grid. The same eight perturbed tolerances as section 1,
// over the shipped 5 s and over 50 s: a 5 s run is 6 ms, of which a file's creation and
// close and the writer thread's start and end are a tenth; over 50 s they are a
// hundredth, and what is left is the cost per step.
void per_step_against_logging_off(const BlockRegistry& reg, bool quick, const fs::path& tmp) {
  LoadedDiagram d = fig5(reg, true, /*shipped_log=*/true);
  SimulationSettings s = d.spec.simulation;
  s.solver.rtol = 1e-6;
  const int K = kPerturbedTolerances;
  RunDescription desc;
  desc.diagram_name = d.spec.name;
  desc.diagram_file = "fig5";
  desc.diagram_text = d.spec.text;
  desc.settings = s;
  desc.formats = {"hdf5"};
  const auto hdf5 = [&](const SimulationSettings& sk) {
    Hdf5Sink file(fresh(tmp / "bench.h5"), desc);
    WriterThread writer(file);  // as `blocksim run` writes: evaluation and I/O on a writer thread
    return simulate(*d.diagram, sk, writer);
  };
  const auto off = [&](const SimulationSettings& sk) {
    SimulationSettings o = sk;
    o.output_interval = sk.t_final;
    NullSink null;
    return simulate(*d.diagram, o, null);
  };
  double ratio_off[2] = {0, 0}, ratio_hand[2] = {0, 0};
  for (int len = 0; len < 2; ++len) {
    const double tf = len == 0 ? 5.0 : 50.0;
    const int reps = len == 0 ? (quick ? 3 : 9) : (quick ? 1 : 3);
    const PerStepTimes p = engine_against_hand_written(s, tf, 1e-3, reps, {hdf5, off});
    const double t_h5 = p.engine_time[0], t_off = p.engine_time[1], t_hand = p.hand_time;
    const long steps_h5 = p.engine_steps[0], steps_off = p.engine_steps[1], steps_hand = p.hand_steps;
    ratio_off[len] = (t_h5 / steps_h5) / (t_off / steps_off);
    ratio_hand[len] = (t_h5 / steps_h5) / (t_hand / steps_hand);
    std::printf("Figure 5 over %.0f s, 1 ms grid, %d tolerances, median of %d runs each (alternating):\n\n", tf, K,
                reps);
    std::printf("| | HDF5, 10 signals | logging off | hand-written, storing x |\n|---|---|---|---|\n");
    std::printf("| total [s] | %.4g | %.4g | %.4g |\n", t_h5, t_off, t_hand);
    std::printf("| steps | %ld | %ld | %ld |\n", steps_h5, steps_off, steps_hand);
    std::printf("| time per step [us] | %.3f | %.3f | %.3f |\n", 1e6 * t_h5 / steps_h5, 1e6 * t_off / steps_off,
                1e6 * t_hand / steps_hand);
    std::printf("| HDF5 per step / this | 1 | %.2f | %.2f |\n\n", ratio_off[len], ratio_hand[len]);
  }
  std::printf("Target: HDF5 logging <= 1.2x logging off per step: %s (%.2f over 50 s; %.2f over 5 s)\n",
              ratio_off[1] <= 1.2 ? "MET" : "NOT MET", ratio_off[1], ratio_off[0]);
  std::printf("Target: HDF5 logging <= 1.3x the hand-written loop per step: %s (%.2f over 50 s; %.2f over 5 s)\n\n",
              ratio_hand[1] <= 1.3 ? "MET" : "NOT MET", ratio_hand[1], ratio_hand[0]);
}

// Where the time of (a) goes: one tolerance, 5 s and 50 s, each piece added in turn.
void where_the_time_goes(const BlockRegistry& reg, bool quick, const fs::path& tmp) {
  LoadedDiagram d = fig5(reg, true, /*shipped_log=*/true);
  RunDescription desc;
  desc.diagram_name = d.spec.name;
  desc.diagram_text = d.spec.text;
  desc.formats = {"hdf5"};
  const int reps = quick ? 5 : 15;
  std::printf("Where the time goes (rtol 1e-6, 1 ms grid, median of %d):\n\n", reps);
  std::printf("| | 5 s [ms] | 50 s [ms] | 50 s - 5 s, per step [us] | / logging off |\n|---|---|---|---|---|\n");
  std::size_t shared_rows = 0, all_rows = 0;  // rows the solver's thread evaluated (writer behind)
  // The variants alternate run by run (as in (a)): the shared machine's speed drifts
  // over seconds, and a variant timed in one stretch of its own measured its stretch.
  constexpr int kVariants = 5;
  double t[kVariants][2];
  long steps[kVariants][2];
  for (int len = 0; len < 2; ++len) {
    std::vector<double> times[kVariants];
    for (int rep = 0; rep < reps; ++rep) {
      for (int variant = 0; variant < kVariants; ++variant) {
        SimulationSettings sk = d.spec.simulation;
        sk.solver.rtol = 1e-6;
        sk.t_final = len == 0 ? 5 : 50;
        sk.output_interval = variant == 0 ? sk.t_final : 1e-3;
        desc.settings = sk;
        SimulationResult r;
        times[variant].push_back(time_once([&] {
          if (variant == 0 || variant == 1) {  // logging off; rows evaluated inline, dropped
            NullSink null;
            r = simulate(*d.diagram, sk, null);
          } else if (variant == 2) {  // rows' states to a writer thread that evaluates and drops them
            NullSink null;
            WriterThread writer(null);
            r = simulate(*d.diagram, sk, writer);
          } else {  // ... and writes them to HDF5 (4: the solver's thread never evaluates rows)
            Hdf5Sink file(fresh(tmp / "bench.h5"), desc);
            WriterThread writer(file);
            if (variant == 4) writer.set_share_after(std::numeric_limits<std::size_t>::max());
            r = simulate(*d.diagram, sk, writer);
            if (variant == 3) shared_rows += writer.rows_evaluated_by_caller(), all_rows += r.rows();
          }
        }));
        steps[variant][len] = r.stats.steps;
      }
    }
    for (int variant = 0; variant < kVariants; ++variant) t[variant][len] = median(times[variant]);
  }
  const auto marginal = [&](int v) { return (t[v][1] - t[v][0]) / static_cast<double>(steps[v][1] - steps[v][0]); };
  static const char* names[] = {"logging off", "1 ms rows, evaluated inline, dropped",
                                "1 ms rows, writer thread, dropped", "1 ms rows, writer thread, HDF5",
                                "the same, the solver's thread never evaluating rows"};
  for (int variant = 0; variant < kVariants; ++variant)
    std::printf("| %s | %.3f | %.3f | %.3f | %.2f |\n", names[variant], 1e3 * t[variant][0], 1e3 * t[variant][1],
                1e6 * marginal(variant), marginal(variant) / marginal(0));
  std::printf(
      "\nRows the solver's thread evaluated itself in the HDF5 runs (the writer 16 blocks behind): %zu of %zu\n\n",
      shared_rows, all_rows);
}

// When the writer cannot keep pace alone: the shipped 1e-4 s grid (50 k rows in 5 s) to
// HDF5, with the solver's thread sharing the evaluation when 2 or 16 (the default) blocks
// wait, or never. Alternating, as above.
void writer_behind(const BlockRegistry& reg, bool quick, const fs::path& tmp) {
  LoadedDiagram d = fig5(reg, true, /*shipped_log=*/true);
  RunDescription desc;
  desc.diagram_name = d.spec.name;
  desc.diagram_text = d.spec.text;
  desc.formats = {"hdf5"};
  SimulationSettings sk = d.spec.simulation;
  sk.solver.rtol = 1e-6;
  sk.output_interval = 1e-4;
  desc.settings = sk;
  const std::size_t thresholds[] = {2, 16, std::numeric_limits<std::size_t>::max()};
  constexpr int kThresholds = 3;
  const int reps = quick ? 3 : 9;
  std::vector<double> times[kThresholds];
  std::size_t shared[kThresholds] = {0, 0, 0}, rows = 0;
  for (int rep = 0; rep < reps; ++rep)
    for (int v = 0; v < kThresholds; ++v)
      times[v].push_back(time_once([&] {
        Hdf5Sink file(fresh(tmp / "bench.h5"), desc);
        WriterThread writer(file);
        writer.set_share_after(thresholds[v]);
        const SimulationResult r = simulate(*d.diagram, sk, writer);
        shared[v] = writer.rows_evaluated_by_caller();
        rows = r.rows();
      }));
  std::printf("The writer behind: 5 s at 1e-4 s (%zu rows) to HDF5, median of %d (alternating):\n\n", rows, reps);
  std::printf(
      "| the solver's thread evaluates rows when | run [ms] | rows it evaluated (last run) | / never |\n"
      "|---|---|---|---|\n");
  const double never = median(times[2]);
  static const char* labels[] = {"2 blocks wait", "16 blocks wait (the default)", "never"};
  for (int v = 0; v < kThresholds; ++v)
    std::printf("| %s | %.1f | %zu | %.2f |\n", labels[v], 1e3 * median(times[v]), shared[v], median(times[v]) / never);
  std::printf("\n");
}

// (b) CSV formatting on its own: the rows of the shipped figure-5 run (1e-4 s grid).
void csv_formatting(const BlockRegistry& reg, bool quick) {
  const std::string file = std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_nmpc_estimator49.json";
  LoadedDiagram d = load_diagram(file, reg);
  SimulationResult r = simulate(*d.diagram, d.spec.simulation);
  const LogLayout layout = LogLayout::of(*d.diagram);
  const int w = layout.width();
  std::vector<RowBlock> blocks;
  const std::size_t cap = rows_per_block(w);
  for (std::size_t i = 0; i < r.rows(); ++i) {
    if (blocks.empty() || blocks.back().full()) blocks.emplace_back(w, cap);
    double* row = blocks.back().append(r.times[i], static_cast<long>(i), r.kinds[i]);
    std::copy(r.values.begin() + static_cast<long>(i) * w, r.values.begin() + static_cast<long>(i + 1) * w, row);
  }
  std::vector<char> buf;
  std::size_t bytes = 0;
  const double t = median_time(quick ? 3 : 9, [&] {
    bytes = 0;
    for (const auto& b : blocks) bytes += format_csv_rows(b, layout, buf);
  });
  const double mbs = bytes / t / 1e6;
  std::printf("CSV formatting: %zu rows x %d columns, %.1f MB in %.4g s: %.0f MB/s\n", r.rows(), w, bytes / 1e6, t,
              mbs);
  std::printf("Target: CSV writer formats >= 150 MB/s: %s (%.0f MB/s)\n\n", mbs >= 150 ? "MET" : "NOT MET", mbs);
}

// (c) Whole processes: the shipped figure-5 run (50 k rows) with each format against the
// same run with logging off; then the peak memory of a 100 s run logging at 1e-4 s.
void whole_processes(bool quick, const fs::path& tmp) {
  const std::string file = std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_nmpc_estimator49.json";
  const std::string out = (tmp / "run").string();
  const int reps = quick ? 3 : 7;
  auto whole = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = {"run", file, "--out", out, "-q"};
    args.insert(args.end(), extra.begin(), extra.end());
    return median_time(reps, [&] { run_process(args); });
  };
  // One output interval over the whole run: max_steps (steps between two outputs) raised.
  const double off = whole({"--output-interval", "5", "--max-steps", "100000000"});
  std::printf("Whole `blocksim run` of the shipped figure-5 diagram (5 s, 1e-4 s grid: 50 k rows), median of %d:\n\n",
              reps);
  std::printf("| format | wall [s] | / logging off |\n|---|---|---|\n");
  std::printf("| logging off (--output-interval 5) | %.4g | 1.00 |\n", off);
  double hdf5_ratio = 0;
  for (const char* f : {"csv", "hdf5", "mat", "csv,hdf5"}) {
    const double t = whole({"--format", f});
    if (std::string(f) == "hdf5") hdf5_ratio = t / off;
    std::printf("| %s | %.4g | %.2f |\n", f, t, t / off);
  }
  const double gz = whole({"--format", "hdf5", "--compression", "gzip"});
  std::printf("| hdf5, --compression gzip | %.4g | %.2f |\n\n", gz, gz / off);
  std::printf("Target: --format hdf5 <= 3x logging off: %s (%.2f)\n\n", hdf5_ratio <= 3 ? "MET" : "NOT MET",
              hdf5_ratio);

  const std::string tf = quick ? "20" : "100";
  std::printf("Peak memory (max RSS) of a %s s figure-5 run logging at 1e-4 s (%s k rows):\n\n", tf.c_str(),
              quick ? "200" : "1 000");
  std::printf("| format | wall [s] | peak memory [MiB] |\n|---|---|---|\n");
  double worst = 0;
  // The child's own peak (VmHWM, in stats.json): ru_maxrss of a spawned child includes
  // this process's memory at the time of the spawn.
  auto peak = [&] {
    std::ifstream in(fs::path(out) / "stats.json");
    std::stringstream ss;
    ss << in.rdbuf();
    return nlohmann::json::parse(ss.str()).value("peak_memory_mib", -1.0);
  };
  for (const char* f : {"csv", "hdf5", "mat"}) {
    const double t = run_process({"run", file, "--out", out, "-q", "--t-final", tf, "--format", f}).first;
    const double mib = peak();
    worst = std::max(worst, mib);
    std::printf("| %s | %.3g | %.1f |\n", f, t, mib);
  }
  const double t_off = run_process({"run", file, "--out", out, "-q", "--t-final", tf, "--output-interval", tf,
                                    "--max-steps", "100000000"})
                           .first;
  std::printf("| logging off | %.3g | %.1f |\n\n", t_off, peak());
  std::printf("Target: peak memory < 64 MiB with every format: %s (%.1f MiB)\n\n", worst < 64 ? "MET" : "NOT MET",
              worst);
}

}  // namespace

void results_streaming(const BlockRegistry& reg, bool quick) {
  std::printf("## 4. Results that stream\n\n");
  const ScratchFolder tmp("streaming");
  per_step_against_logging_off(reg, quick, tmp.path());
  where_the_time_goes(reg, quick, tmp.path());
  writer_behind(reg, quick, tmp.path());
  csv_formatting(reg, quick);
  whole_processes(quick, tmp.path());
}

}  // namespace blocksim::bench
