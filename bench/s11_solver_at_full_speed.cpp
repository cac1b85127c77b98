// Section 11: the targets of the optimised SUNDIALS build.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"

#include <thread>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "framework/output/csv_sink.hpp"
#include "framework/output/hdf5_sink.hpp"
#include "framework/solve/writer_thread.hpp"
#include "framework/sweep/sweep_runner.hpp"

namespace blocksim::bench {

namespace {

namespace fs = std::filesystem;

// Figure 5 through the engine against the hand-written loop, per step: rows every 0.5 s
// (the integration alone) and rows every 1e-3 s to HDF5 on the writer thread.
void per_step_against_hand_written(const BlockRegistry& reg, bool quick, const fs::path& tmp) {
  LoadedDiagram d = fig5(reg, true, /*shipped_log=*/true);
  RunDescription desc;
  desc.diagram_name = d.spec.name;
  desc.diagram_text = d.spec.text;
  desc.formats = {"hdf5"};
  const auto hdf5 = [&](const SimulationSettings& sk) {
    desc.settings = sk;
    Hdf5Sink file(fresh(tmp / "speed.h5"), desc);
    WriterThread writer(file);
    return simulate(*d.diagram, sk, writer);
  };
  const auto off = [&](const SimulationSettings& sk) {
    NullSink null;
    return simulate(*d.diagram, sk, null);
  };
  auto row = [](const char* what, double tf, const PerStepTimes& p) {
    std::printf("| %s, %.0f s | %ld | %ld | %.3f | %.3f | %.2f |\n", what, tf, p.engine_steps[0], p.hand_steps,
                1e6 * p.engine_time[0] / static_cast<double>(p.engine_steps[0]),
                1e6 * p.hand_time / static_cast<double>(p.hand_steps), p.ratio_to_hand(0));
    return p.ratio_to_hand(0);
  };
  std::printf("Figure 5 (estimator 49, BDF, rtol 1e-6 perturbed %d ways, median of runs alternating):\n\n",
              kPerturbedTolerances);
  std::printf(
      "| engine | steps | hand-written steps | engine per step [us] | hand-written per step [us] | ratio |\n"
      "|---|---|---|---|---|---|\n");
  const int reps = quick ? 1 : 5;
  const double integ =
      row("rows every 0.5 s", 50.0, engine_against_hand_written(d.spec.simulation, 50.0, 0.5, reps, {off}));
  const double h5 =
      row("rows every 1e-3 s to HDF5", 50.0, engine_against_hand_written(d.spec.simulation, 50.0, 1e-3, reps, {hdf5}));
  std::printf("\nTarget: integration alone <= 1.1x the hand-written loop per step: %s (%.2f)\n",
              integ <= 1.1 ? "MET" : "NOT MET", integ);
  std::printf("Target: rows every 1e-3 s to HDF5 <= 1.25x the hand-written loop per step: %s (%.2f)\n\n",
              h5 <= 1.25 ? "MET" : "NOT MET", h5);
}

// A whole `blocksim run` process of the shipped figure 5 (5 s, 1e-4 s rows to CSV, as
// shipped) against its integration in this process: the same diagram and settings, the
// same rows written to a CSV file by the writer thread, without the process's start,
// loading and results folder. Logging off is printed beside it.
void whole_run_against_integration(const BlockRegistry& reg, bool quick, const fs::path& tmp) {
  const std::string file = std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_nmpc_estimator49.json";
  const std::string out = (tmp / "run").string();
  const int reps = quick ? 3 : 11;
  std::vector<double> whole, integration, off_times;
  LoadedDiagram shipped = load_diagram(file, reg);
  for (int rep = 0; rep < reps; ++rep) {
    whole.push_back(run_process({"run", file, "--out", out, "-q"}).first);
    integration.push_back(time_once([&] {
      CsvSink csv(fresh(tmp / "integration.csv"));
      WriterThread writer(csv);
      simulate(*shipped.diagram, shipped.spec.simulation, writer);
    }));
    SimulationSettings off = shipped.spec.simulation;
    off.output_interval = off.t_final;
    off.solver.max_steps = 100000000;
    off_times.push_back(time_once([&] {
      NullSink null;
      simulate(*shipped.diagram, off, null);
    }));
  }
  const double proc = median(whole) / median(integration);
  std::printf(
      "Whole `blocksim run` of the shipped figure-5 diagram (50 k rows to CSV; median of %d, alternating): %.4g s; "
      "its integration with the same rows to CSV in this process: %.4g s (logging off: %.4g s)\n",
      reps, median(whole), median(integration), median(off_times));
  std::printf("Target: a whole run <= 2x its integration: %s (%.2f)\n\n", proc <= 2 ? "MET" : "NOT MET", proc);
}

// 100 runs of the figure-7 Monte Carlo, --jobs 1 against --jobs 2, alternating.
void jobs_1_against_2(const BlockRegistry& reg, bool quick, const fs::path& tmp) {
  const std::string src = BLOCKSIM_SOURCE_DIR;
  Diagnostics diags;
  SweepSpec mc = read_sweep_spec(src + "/sweeps/fig7_monte_carlo_estimator49.json", diags);
  mc.samples = quick ? 40 : 100;
  const int reps = quick ? 1 : 3;
  const JobsTimes jt = sweep_jobs_1_against_2(mc, reg, src + "/diagrams/fig7_mismatch_estimator49.json", reps, tmp);
  const double* best = jt.best;
  const unsigned cores = std::thread::hardware_concurrency();
  std::printf("Figure 7 Monte Carlo, %ld runs (best of %d): --jobs 1 %.4g s, --jobs 2 %.4g s: %.2fx on %u core(s)\n",
              mc.samples, reps, best[1], best[2], best[1] / best[2], cores);
  std::printf("Target: --jobs 2 >= 1.8x faster than --jobs 1: %s (%.2f)\n\n",
              cores < 2                  ? "cannot be shown on one core"
              : best[1] / best[2] >= 1.8 ? "MET"
                                         : "NOT MET",
              best[1] / best[2]);
}

// The same runs with a blocksim built against another SUNDIALS: the run's own time
// (stats.json's wall_time_s: integration and logging, not the process's start or loading)
// with rows every 0.5 s (the integration) and every 1e-3 s to HDF5, and the whole process
// of the shipped run (1e-4 s rows to CSV), alternating run by run.
void against_baseline(bool quick, const std::string& baseline, const fs::path& tmp) {
  const std::string file = std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_nmpc_estimator49.json";
  const std::string out = (tmp / "run").string();
  const int reps = quick ? 3 : 11;
  const std::string out2 = (tmp / "run2").string();
  auto run_time = [](const std::string& dir) {
    return nlohmann::json::parse(slurp_file(fs::path(dir) / "stats.json")).value("wall_time_s", -1.0);
  };
  struct Variant {
    const char* what;
    std::vector<std::string> extra;
    bool whole;
    std::vector<double> ours, theirs;
  };
  std::vector<Variant> variants = {{"figure 5, rows every 0.5 s (the integration): the run",
                                    {"--output-interval", "0.5", "--format", "csv"},
                                    false,
                                    {},
                                    {}},
                                   {"figure 5, rows every 1e-3 s to HDF5: the run",
                                    {"--output-interval", "1e-3", "--format", "hdf5"},
                                    false,
                                    {},
                                    {}},
                                   {"the shipped figure-5 run (1e-4 s rows to CSV), whole process", {}, true, {}, {}}};
  bool same = true;
  for (int rep = 0; rep < reps; ++rep)
    for (auto& v : variants) {
      std::vector<std::string> a = {"run", file, "--out", out, "-q"}, b = {"run", file, "--out", out2, "-q"};
      a.insert(a.end(), v.extra.begin(), v.extra.end());
      b.insert(b.end(), v.extra.begin(), v.extra.end());
      const double wa = run_process(a).first;
      v.ours.push_back(v.whole ? wa : run_time(out));
      const double wb = run_process(b, baseline).first;
      v.theirs.push_back(v.whole ? wb : run_time(out2));
      if (v.extra.empty() || v.extra.back() == "csv")
        same = same && slurp_file(fs::path(out) / "signals.csv") == slurp_file(fs::path(out2) / "signals.csv");
    }
  std::printf("Against %s (median of %d, alternating):\n\n", baseline.c_str(), reps);
  std::printf("| | this build [s] | baseline [s] | speed-up |\n|---|---|---|---|\n");
  for (const auto& v : variants)
    std::printf("| %s | %.4g | %.4g | %.2f |\n", v.what, median(v.ours), median(v.theirs),
                median(v.theirs) / median(v.ours));
  const double speedup = median(variants[0].theirs) / median(variants[0].ours);
  std::printf("\nsignals.csv the same bytes with both libraries: %s\n", same ? "yes" : "NO");
  std::printf("Target: figure 5's run (its integration) >= 2x faster than with Debian's SUNDIALS: %s (%.2f)\n\n",
              speedup >= 2 ? "MET" : "NOT MET", speedup);
}

}  // namespace

// Section 11: the targets of the optimised SUNDIALS build, each a ratio measured in this
// run against the hand-written loop integrated by the same library (the one this program
// links: see the first line printed). `baseline` is a blocksim program built against
// another SUNDIALS (Debian's, -DBLOCKSIM_SUNDIALS=system) for the last comparison.
void solver_at_full_speed(const BlockRegistry& reg, bool quick, const std::string& baseline) {
  std::printf("## 11. The solver at full speed\n\n");
  const ScratchFolder tmp("speed");
  per_step_against_hand_written(reg, quick, tmp.path());
  whole_run_against_integration(reg, quick, tmp.path());
  jobs_1_against_2(reg, quick, tmp.path());
  if (baseline.empty() || !fs::exists(baseline))
    std::printf(
        "Against a blocksim linked with Debian's SUNDIALS: not measured (give --baseline PATH to a blocksim built "
        "with -DBLOCKSIM_SUNDIALS=system, e.g. build-system/blocksim from scripts/bench_baseline.sh)\n\n");
  else
    against_baseline(quick, baseline, tmp.path());
}

}  // namespace blocksim::bench
