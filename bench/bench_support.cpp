#include "bench/bench_support.hpp"

#include <Eigen/Cholesky>

#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "framework/sweep/sweep_runner.hpp"

extern char** environ;

namespace blocksim::bench {

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double median(std::vector<double> ts) {
  std::sort(ts.begin(), ts.end());
  return ts[ts.size() / 2];
}

RunStats run_hand_written(const SolverSettings& settings, double out_dt, std::vector<double>& log, double t_final) {
  // The step budget as the simulator sets it (0 in the settings means automatic).
  SimulationSettings budget;
  budget.t_final = t_final;
  budget.solver = settings;
  SolverSettings s = settings;
  s.max_steps = budget.effective_max_steps();
  HandWrittenFig5 sys;
  auto integ = make_cvode_integrator(s, sys);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(10);
  x[4] = x[5] = kXhat0;
  log.clear();
  log.reserve(static_cast<std::size_t>(10 * (t_final / out_dt + 4)));
  const auto store = [&] { log.insert(log.end(), x.data(), x.data() + x.size()); };
  const double seg[4] = {0.0, 0.5, 4.0, t_final};
  const double bval[3] = {0.0, 10.0, 0.0};
  long k = 1;
  for (int i = 0; i < 3; ++i) {
    sys.b = bval[i];
    integ->start(seg[i], x, seg[i + 1]);
    for (; k * out_dt < seg[i + 1] - 1e-12; ++k) {
      integ->advance(k * out_dt, x);
      store();
    }
    integ->advance(seg[i + 1], x);
    store();
  }
  return {integ->stats().steps, sys.evals, x[0]};
}

LoadedDiagram fig5(const BlockRegistry& reg, bool peaking, bool shipped_log) {
  nlohmann::json d =
      nlohmann::json::parse(slurp_file(std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_nmpc_estimator49.json"));
  // The controller is a subsystem file; the diagram is loaded from text, so its path is
  // made absolute, and its saturation's zero crossings are switched off.
  for (auto& b : d["blocks"])
    if (b.contains("subsystem")) {
      b["subsystem"] = std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/" + b["subsystem"].get<std::string>();
      b["params"]["saturation_events"] = false;
    }
  if (!shipped_log) d["log"] = {"plant.y"};
  d.erase("plots");
  d["simulation"]["output_interval"] = 1e-3;
  if (!peaking)
    for (auto& b : d["blocks"])
      if (b["name"] == "observer") b["params"]["x_hat0"] = {0.0, 0.0, 0.0, 0.0};
  return load_diagram_text(d.dump(), reg, std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5");
}

std::filesystem::path fresh(const std::filesystem::path& p) {
  std::error_code ec;
  std::filesystem::remove(p, ec);
  return p;
}

std::pair<double, double> run_process(const std::vector<std::string>& args, const std::string& program) {
  std::vector<char*> argv;
  const std::string exe = program.empty() ? std::string(BLOCKSIM_EXE) : program;
  argv.push_back(const_cast<char*>(exe.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const auto t0 = Clock::now();
  pid_t pid;
  if (posix_spawn(&pid, exe.c_str(), nullptr, nullptr, argv.data(), environ) != 0) return {-1, -1};
  int status = 0;
  struct rusage ru {};
  wait4(pid, &status, 0, &ru);
  const double wall = seconds_since(t0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) std::printf("(blocksim exited with status %d)\n", status);
  return {wall, static_cast<double>(ru.ru_maxrss) / 1024.0};
}

std::string slurp_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

ScratchFolder::ScratchFolder(const std::string& name)
    : path_(std::filesystem::temp_directory_path() / ("blocksim-bench-" + name + "-" + std::to_string(::getpid()))) {
  std::filesystem::create_directories(path_);
}

ScratchFolder::~ScratchFolder() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

PerStepTimes engine_against_hand_written(
    const SimulationSettings& base, double t_final, double out_dt, int reps,
    const std::vector<std::function<SimulationResult(const SimulationSettings&)>>& engines) {
  PerStepTimes out;
  out.engine_time.assign(engines.size(), 0.0);
  out.engine_steps.assign(engines.size(), 0);
  std::vector<double> log;
  for (int k = 0; k < kPerturbedTolerances; ++k) {
    SimulationSettings sk = base;
    sk.t_final = t_final;
    sk.solver.rtol = 1e-6 * (1.0 + 1e-6 * k);
    sk.output_interval = out_dt;
    std::vector<SimulationResult> r(engines.size());
    RunStats h;
    // Alternating, so that a slow minute of the shared machine hits every variant alike.
    std::vector<std::vector<double>> times(engines.size());
    std::vector<double> hand;
    for (int rep = 0; rep < reps; ++rep) {
      for (std::size_t e = 0; e < engines.size(); ++e) times[e].push_back(time_once([&] { r[e] = engines[e](sk); }));
      hand.push_back(time_once([&] { h = run_hand_written(sk.solver, out_dt, log, t_final); }));
    }
    for (std::size_t e = 0; e < engines.size(); ++e) {
      out.engine_time[e] += median(times[e]);
      out.engine_steps[e] += r[e].stats.steps;
    }
    out.hand_time += median(hand);
    out.hand_steps += h.steps;
  }
  return out;
}

JobsTimes sweep_jobs_1_against_2(const SweepSpec& spec, const BlockRegistry& reg, const std::string& diagram, int reps,
                                 const std::filesystem::path& dir) {
  JobsTimes out;
  SweepOptions opt;
  opt.diagram = diagram;
  for (int rep = 0; rep < reps; ++rep)
    for (int jobs : {1, 2}) {
      opt.jobs = jobs;
      opt.out = dir / ("jobs" + std::to_string(jobs) + "-" + std::to_string(rep));
      SweepOutcome o;
      out.best[jobs] = std::min(out.best[jobs], time_once([&] { o = run_sweep(spec, reg, opt); }));
      out.runs = o.runs_selected;
    }
  out.same_summaries = slurp_file(opt.out.parent_path() / ("jobs1-" + std::to_string(reps - 1)) / "summary.csv") ==
                       slurp_file(opt.out / "summary.csv");
  return out;
}

}  // namespace blocksim::bench
