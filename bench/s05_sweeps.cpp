// Section 5: sweeps: runs per second with --jobs 2 against --jobs 1 on a figure-7 Monte
// Carlo, and a sweep's cost per run outside integration on figure 5.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"

#include <fstream>
#include <thread>
#include <unistd.h>

#include "framework/sweep/metrics.hpp"
#include "framework/sweep/sweep_runner.hpp"

namespace blocksim::bench {

void sweeps(const BlockRegistry& reg, bool quick) {
  std::printf("## 5. Sweeps\n\n");
  namespace fs = std::filesystem;
  const ScratchFolder scratch("sweep");
  const fs::path& tmp = scratch.path();
  const std::string src = BLOCKSIM_SOURCE_DIR;

  // (a) A 200-run Monte Carlo of figure 7 (estimator 49: random payload and friction),
  // metrics on a 1 ms grid, with 1 and 2 jobs, alternately, five times each.
  Diagnostics d;
  SweepSpec mc = read_sweep_spec(src + "/sweeps/fig7_monte_carlo_estimator49.json", d);
  if (!d.empty()) {
    std::printf("cannot read the sweep spec: %s\n", d.to_string("spec").c_str());
    return;
  }
  mc.samples = quick ? 60 : 200;
  const int reps = quick ? 2 : 5;
  const JobsTimes jt = sweep_jobs_1_against_2(mc, reg, src + "/diagrams/fig7_mismatch_estimator49.json", reps, tmp);
  std::printf("Figure 7 Monte Carlo, %ld runs (best of %d each, alternating):\n\n", jt.runs, reps);
  std::printf("| jobs | wall [s] | runs/s |\n|---|---|---|\n");
  for (int j : {1, 2}) std::printf("| %d | %.4g | %.1f |\n", j, jt.best[j], static_cast<double>(jt.runs) / jt.best[j]);
  const unsigned cores = std::thread::hardware_concurrency();
  const double speedup = jt.best[1] / jt.best[2];
  std::printf(
      "\nSpeed-up of --jobs 2: %.2fx on %u core(s) (target >= 1.8x on 2 cores: %s); summaries identical: %s\n\n",
      speedup, cores,
      cores < 2        ? "cannot be shown on one core"
      : speedup >= 1.8 ? "MET"
                       : "NOT MET",
      jt.same_summaries ? "yes" : "NO");

  // (b) The cost per run outside integration: a figure-5 sweep of 40 runs over the plant's
  // m2 (--jobs 1) against the same 40 integrations of diagrams built beforehand, logging
  // the same signal on the same grid into a metrics sink.
  SweepSpec s5;
  SweepAxis m2;
  m2.name = "m2";
  m2.targets = {{"plant.m2", 0.0, 1.0}};
  for (int i = 0; i < 40; ++i) m2.values.push_back(4.0 + 0.05 * i);
  s5.grid = {m2};
  s5.set = {{"simulation.output_interval", 1e-3}};
  MetricSpec e;
  e.name = "e_max";
  e.kind = MetricKind::max_abs;
  e.signal = "tracking_error.y";
  s5.metrics = {e};
  SweepOptions o5;
  o5.diagram = src + "/diagrams/fig5_nmpc_estimator49.json";
  o5.jobs = 1;
  double sweep_best = 1e30, integ_best = 1e30, load_best = 1e30, runs_best = 1e30;
  for (int rep = 0; rep < (quick ? 2 : 5); ++rep) {
    o5.out = tmp / "fig5";
    auto t0 = Clock::now();
    run_sweep(s5, reg, o5);
    sweep_best = std::min(sweep_best, seconds_since(t0));
    {  // each run's own time (load, integrate, metrics, its row), from timings.csv
      std::ifstream in(o5.out / "timings.csv");
      std::string line;
      std::getline(in, line);
      double sum = 0;
      while (std::getline(in, line)) sum += std::stod(line.substr(line.find(',') + 1));
      runs_best = std::min(runs_best, sum);
    }
    std::vector<LoadedDiagram> built;
    t0 = Clock::now();
    for (double v : m2.values) {
      LoadOptions lo;
      lo.set = {{"simulation.output_interval", 1e-3}, {"plant.m2", v}};
      lo.log = std::vector<LogSpec>{LogSpec{"tracking_error.y", Origin(JsonPath::raw("bench")), 0}};
      built.push_back(load_diagram(o5.diagram, reg, lo));
    }
    load_best = std::min(load_best, seconds_since(t0));
    t0 = Clock::now();
    for (auto& b : built) {
      MetricsSink sink(s5.metrics);
      simulate(*b.diagram, b.spec.simulation, sink);
    }
    integ_best = std::min(integ_best, seconds_since(t0));
  }
  std::printf("Figure 5, 40 runs over plant.m2 (--jobs 1, best of %d):\n\n", quick ? 2 : 5);
  std::printf("| | total [s] | per run [ms] |\n|---|---|---|\n");
  std::printf("| whole sweep (checks, loading, integration, metrics, summary files) | %.4g | %.3f |\n", sweep_best,
              1e3 * sweep_best / 40);
  std::printf("| the runs themselves (timings.csv: load, integrate, metrics, row) | %.4g | %.3f |\n", runs_best,
              1e3 * runs_best / 40);
  std::printf("| integration alone (diagrams built beforehand, same log, metrics sink) | %.4g | %.3f |\n", integ_best,
              1e3 * integ_best / 40);
  std::printf("| loading alone (parse, overrides, build) | %.4g | %.3f |\n", load_best, 1e3 * load_best / 40);
  const double overhead = (runs_best - integ_best) / integ_best;
  std::printf(
      "\nPer-run cost outside integration: %.1f %% of a run's integration (target < 10 %%: %s); once per sweep "
      "(checks, the summary files written at the start and the end): %.1f ms\n\n",
      100 * overhead, overhead < 0.10 ? "MET" : "NOT MET", 1e3 * (sweep_best - runs_best));
}

}  // namespace blocksim::bench
