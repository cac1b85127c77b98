// blocksim benchmarks (see bench/README.md):
//  1. engine overhead: the figure-5 loop through the engine against the same equations
//     written by hand as one monolithic right-hand side, both integrated by the same CVODE
//     configuration (blocksim's own CVODE integrator: BDF, rtol 1e-6, dense);
//  2. scaling with diagram size: a chain of N gain blocks, N = 10 ... 10 000;
//  3. scaling with solver work: BDF at rtol 1e-4 ... 1e-10 on figure 5;
//  4. results that stream: logging to HDF5 against logging off and against the
//     hand-written loop storing its state, CSV formatting speed, whole `blocksim run`
//     processes and their peak memory;
//  5. sweeps: runs per second with --jobs 2 against --jobs 1 on a 200-run figure-7 sweep,
//     and a sweep's cost per run outside integration on figure 5;
//  6. equations in the diagram: the figure-5 plant as an `ode` block (muParser bytecode)
//     against the C++ two_link_arm block, per right-hand-side evaluation and per run;
//  7. Jacobians: a stiff chain of N two-state state_space stages (N = 500: 1000 states)
//     with CVODE's differences and the dense solver, the assembled Jacobian dense, and
//     the assembled Jacobian with KLU; one assembled Jacobian against one difference
//     Jacobian (N right-hand sides); KLU's cost per step at 10 000 and 100 000 states;
//  8. where figures 5 and 7 spend their time (profiled runs);
//  9. arms from URDF: the figure-5 loop on n = 2 (hand-written and URDF), 6 (UR5), 7 (Panda)
//     and a generated 20-link chain: one right-hand side and a whole 5 s run against n.
// Usage: blocksim_bench [--quick] [--section N] [--baseline PATH/TO/blocksim]
#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "blocks/standard_blocks.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/integrator.hpp"
#include "framework/solve/run_context.hpp"
#include "framework/output/csv_sink.hpp"
#include "framework/output/hdf5_sink.hpp"
#include "framework/solve/writer_thread.hpp"
#include "framework/solve/simulator.hpp"
#include "framework/sweep/metrics.hpp"
#include "framework/sweep/sweep_runner.hpp"

#include <spawn.h>
#include <unistd.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <filesystem>

extern char** environ;

using namespace blocksim;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double median(std::vector<double> ts) {
  std::sort(ts.begin(), ts.end());
  return ts[ts.size() / 2];
}

template <class F>
double time_once(F&& f) {
  const auto t0 = Clock::now();
  f();
  return seconds_since(t0);
}

template <class F>
double median_time(int reps, F&& f) {
  std::vector<double> ts;
  for (int i = 0; i < reps; ++i) ts.push_back(time_once(f));
  return median(std::move(ts));
}

// The figure-5 loop (estimator 49, observer, NMPC law, saturation, reference,
// disturbance, plant) written by hand: states [q, qd, xh1, xh2, z], the engine's order.
class HandWrittenFig5 final : public OdeSystem {
 public:
  int size() const override { return 10; }
  const std::string& last_fault() const override { return fault_; }
  double b = 0.0;  // the disturbance of the current segment
  long evals = 0;

  static void model(const Eigen::Vector2d& q, const Eigen::Vector2d& qd, Eigen::Matrix2d& D, Eigen::Vector2d& h) {
    const double m1 = 10, l1 = 1, lc1 = 0.5, I1 = 10.0 / 12, m2 = 5, lc2 = 0.5, I2 = 5.0 / 12, g = 9.81;
    const double c2 = std::cos(q[1]), s2 = std::sin(q[1]), c12 = std::cos(q[0] + q[1]);
    D(0, 0) = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * c2) + I1 + I2;
    D(0, 1) = D(1, 0) = m2 * (lc2 * lc2 + l1 * lc2 * c2) + I2;
    D(1, 1) = m2 * lc2 * lc2 + I2;
    const double hs = m2 * l1 * lc2 * s2;
    h[0] = -hs * qd[1] * qd[0] - hs * (qd[0] + qd[1]) * qd[1] + (m1 * lc1 + m2 * l1) * g * std::cos(q[0]) + m2 * lc2 * g * c12;
    h[1] = hs * qd[0] * qd[0] + m2 * lc2 * g * c12;
  }

  int rhs(double t, const double* xs, double* xd) override {
    ++evals;
    const double K1 = 10.0 / 3.0 * 1e6, K2 = 2500.0, L = 100.0, h1 = 1e4, h2 = 1e8;
    const Eigen::Vector2d q(xs[0], xs[1]), qd(xs[2], xs[3]), xh1(xs[4], xs[5]), xh2(xs[6], xs[7]), z(xs[8], xs[9]);
    const Eigen::Vector2d yr(1 - std::cos(t), 0.5 * (1 - std::cos(2 * t)));
    const Eigen::Vector2d yrd(std::sin(t), std::sin(2 * t));
    const Eigen::Vector2d yrdd(std::cos(t), 2 * std::cos(2 * t));
    const Eigen::Vector2d eta = L * ((xh2 - yrd) + K2 * (xh1 - yr) + K1 * z);
    Eigen::Matrix2d D0, D;
    Eigen::Vector2d h0, h;
    model(xh1, xh2, D0, h0);
    const Eigen::Vector2d u = D0 * (yrdd - K2 * (xh2 - yrd) - K1 * (xh1 - yr)) + h0 - eta;
    const Eigen::Vector2d us = u.cwiseMax(-500.0).cwiseMin(500.0);
    model(q, qd, D, h);
    const Eigen::Vector2d qdd = D.llt().solve(us + Eigen::Vector2d(b, b) - h);
    const Eigen::Vector2d xh2d = D0.llt().solve(us + eta - h0) + h2 * (q - xh1);
    xd[0] = qd[0], xd[1] = qd[1], xd[2] = qdd[0], xd[3] = qdd[1];
    xd[4] = xh2[0] + h1 * (q[0] - xh1[0]), xd[5] = xh2[1] + h1 * (q[1] - xh1[1]);
    xd[6] = xh2d[0], xd[7] = xh2d[1];
    xd[8] = xh1[0] - yr[0], xd[9] = xh1[1] - yr[1];
    return 0;
  }

 private:
  std::string fault_;
};

double g_xhat0 = 0.1;

struct RunStats {
  long steps = 0, rhs = 0;
  double final_q0 = 0;
};

// The same segments (breakpoints 0.5 s and 4 s) and output grid the engine uses; every
// row stores the whole state (10 values) into memory reserved beforehand.
RunStats run_hand_written(const SolverSettings& settings, double out_dt, std::vector<double>& log,
                          double t_final = 5.0) {
  // The step budget as the simulator sets it (0 in the settings means automatic).
  SimulationSettings budget;
  budget.t_final = t_final;
  budget.solver = settings;
  SolverSettings s = settings;
  s.max_steps = budget.effective_max_steps();
  HandWrittenFig5 sys;
  auto integ = make_cvode_integrator(s, sys);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(10);
  x[4] = x[5] = g_xhat0;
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

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Figure 5 as the engine runs it, made comparable: no saturation events (the hand-written
// loop clips), only the plant's angles logged, output every 1 ms.
LoadedDiagram fig5(const BlockRegistry& reg, bool peaking = true, bool shipped_log = false) {
  nlohmann::json d = nlohmann::json::parse(read(std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_nmpc_estimator49.json"));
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

void engine_overhead(const BlockRegistry& reg, int reps) {
  std::printf("## 1. Engine overhead: figure-5 loop, engine vs hand-written monolithic RHS\n\n");
  LoadedDiagram d = fig5(reg);
  SimulationSettings s = d.spec.simulation;
  s.solver.method = "bdf";
  s.solver.rtol = 1e-6;

  // The two right-hand sides agree to rounding at a state along the run.
  SimulationResult er = simulate(*d.diagram, s);
  Eigen::VectorXd x = er.x_final, fe(10), fh(10);
  HandWrittenFig5 hw;
  RunContext ctx(*d.diagram);
  ctx.rhs(4.5, x.data(), fe.data());
  hw.rhs(4.5, x.data(), fh.data());
  const double rhs_diff = ((fe - fh).cwiseAbs().array() / (fh.cwiseAbs().array() + 1e-300)).maxCoeff();

  // Per RHS evaluation.
  const int N = 200000;
  volatile double sink = 0;
  const double te = median_time(5, [&] {
    for (int i = 0; i < N; ++i) {
      ctx.rhs(4.5, x.data(), fe.data());
      sink = sink + fe[3];
    }
  });
  const double th = median_time(5, [&] {
    for (int i = 0; i < N; ++i) {
      hw.rhs(4.5, x.data(), fh.data());
      sink = sink + fh[3];
    }
  });

  // Whole runs. CVODE's step sequence on this loop is chaotic: perturbing rtol by one part
  // in 1e7 moves the step count by +-25 %, and the two RHS differ in the last bit, so they
  // do not take the same steps. Both are run over the same set of slightly perturbed
  // tolerances and compared per step and in total.
  const int K = 8;
  double t_engine = 0, t_hand = 0;
  long steps_e = 0, steps_h = 0, rhs_e = 0, rhs_h = 0;
  std::vector<double> log;
  std::printf("| rtol | engine steps | hand-written steps |\n|---|---|---|\n");
  for (int k = 0; k < K; ++k) {
    SimulationSettings sk = s;
    sk.solver.rtol = 1e-6 * (1.0 + 1e-6 * k);
    SimulationResult r;
    RunStats h;
    t_engine += median_time(reps, [&] { r = simulate(*d.diagram, sk); });
    t_hand += median_time(reps, [&] { h = run_hand_written(sk.solver, 1e-3, log); });
    steps_e += r.stats.steps, steps_h += h.steps, rhs_e += r.rhs_evals, rhs_h += h.rhs;
    std::printf("| %.7g | %ld | %ld |\n", sk.solver.rtol, r.stats.steps, h.steps);
  }
  const double per_step = (t_engine / steps_e) / (t_hand / steps_h);
  std::printf("\n| | engine | hand-written | ratio |\n|---|---|---|---|\n");
  std::printf("| one RHS evaluation [ns] | %.0f | %.0f | %.2f |\n", 1e9 * te / N, 1e9 * th / N, te / th);
  std::printf("| %d runs, median of %d each [s] | %.4g | %.4g | %.2f |\n", K, reps, t_engine, t_hand, t_engine / t_hand);
  std::printf("| steps in the %d runs | %ld | %ld | %.2f |\n", K, steps_e, steps_h, double(steps_e) / steps_h);
  std::printf("| RHS evaluations in the %d runs | %ld | %ld | %.2f |\n", K, rhs_e, rhs_h, double(rhs_e) / rhs_h);
  std::printf("| time per step [us] | %.3f | %.3f | %.2f |\n\n", 1e6 * t_engine / steps_e, 1e6 * t_hand / steps_h, per_step);
  std::printf("RHS agreement at t = 4.5 s: max relative difference %.2g.\n", rhs_diff);
  std::printf("Target: engine <= 1.3x the hand-written loop per step of the same solver: %s (%.2f)\n\n",
              per_step <= 1.3 ? "MET" : "NOT MET", per_step);
}

std::string chain_diagram(int n) {
  std::string s = R"({"name": "chain", "blocks": [{"name": "src", "type": "sine"},)";
  for (int i = 0; i < n; ++i) s += R"({"name": "g)" + std::to_string(i) + R"(", "type": "gain", "params": {"k": 0.999}},)";
  s += R"({"name": "x", "type": "integrator"}], "connections": [)";
  s += R"({"from": "src.y", "to": "g0.u"},)";
  for (int i = 1; i < n; ++i)
    s += R"({"from": "g)" + std::to_string(i - 1) + R"(.y", "to": "g)" + std::to_string(i) + R"(.u"},)";
  s += R"({"from": "g)" + std::to_string(n - 1) + R"(.y", "to": "x.u"}], "log": ["x.y"]})";
  return s;
}

void chain_scaling(const BlockRegistry& reg, bool quick) {
  std::printf("## 2. Scaling with diagram size: a chain of N gain blocks\n\n");
  std::printf("| N | load + validate + schedule [ms] | per block [us] | one RHS [us] | per block [ns] |\n|---|---|---|---|---|\n");
  for (int n : {10, 100, 1000, 10000}) {
    if (quick && n > 1000) break;
    const std::string text = chain_diagram(n);
    LoadedDiagram d;
    const double tl = median_time(5, [&] { d = load_diagram_text(text, reg, "chain"); });
    Eigen::VectorXd x = Eigen::VectorXd::Ones(1), xd(1);
    const int reps = std::max(100, 2000000 / n);
    RunContext ctx(*d.diagram);
    const double tr = median_time(5, [&] {
      for (int i = 0; i < reps; ++i) ctx.rhs(0.1, x.data(), xd.data());
    });
    std::printf("| %d | %.3f | %.2f | %.3f | %.1f |\n", n, 1e3 * tl, 1e6 * tl / n, 1e6 * tr / reps, 1e9 * tr / reps / n);
  }
  std::printf("\n");
}

void tolerance_scaling(const BlockRegistry& reg) {
  std::printf("## 3. Scaling with solver work: BDF on figure 5\n\n");
  LoadedDiagram d = fig5(reg);
  SimulationSettings s = d.spec.simulation;
  s.solver.rtol = 1e-12;
  s.solver.atol = 1e-14;
  const SimulationResult ref = simulate(*d.diagram, s);
  std::printf("| rtol | steps | RHS evals | Jacobians | wall [s] | max error of q vs rtol 1e-12 [rad] |\n|---|---|---|---|---|---|\n");
  for (double rtol : {1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10}) {
    s.solver.rtol = rtol;
    s.solver.atol = 1e-3 * rtol;
    SimulationResult r;
    const double t = median_time(3, [&] { r = simulate(*d.diagram, s); });
    double err = 0;
    for (std::size_t i = 0; i < std::min(r.values.size(), ref.values.size()); ++i)
      err = std::max(err, std::abs(r.values[i] - ref.values[i]));
    std::printf("| %.0e | %ld | %ld | %ld | %.4g | %.3g%s |\n", rtol, r.stats.steps, r.rhs_evals, r.stats.jac_evals, t, err,
                r.complete ? "" : " (failed)");
  }
  std::printf("\n");
}


// A piecewise_constant source with N switching times (every 1 ms) into an integrator: each
// switching time is a breakpoint (a CVODE restart), so the run's work is linear in N when
// the block finds its interval in O(log N) (it was a linear scan: O(N^2) in all).
void switching_scaling(const BlockRegistry& reg, bool quick) {
  std::printf("### Switching times: piecewise_constant with N breakpoints\n\n");
  std::printf("| N | run [s] | per switching time [us] |\n|---|---|---|\n");
  double prev = 0;
  for (int n : {1000, 10000, quick ? 30000 : 100000}) {
    nlohmann::json times = nlohmann::json::array(), values = nlohmann::json::array();
    for (int i = 0; i < n; ++i) {
      times.push_back(1e-3 * (i + 1));
      values.push_back({static_cast<double>(i % 2)});
    }
    const double tf = 1e-3 * (n + 1);
    nlohmann::json d = {{"name", "switching"},
                        {"blocks", {{{"name", "src"}, {"type", "piecewise_constant"},
                                     {"params", {{"times", times}, {"values", values}, {"initial", 0.0}}}},
                                    {{"name", "x"}, {"type", "integrator"}}}},
                        {"connections", {{{"from", "src.y"}, {"to", "x.u"}}}},
                        {"log", {"x.y"}},
                        {"simulation", {{"t_final", tf}, {"output_interval", tf}, {"solver", "bdf"}}}};
    LoadedDiagram ld = load_diagram_text(d.dump(), reg);
    SimulationResult r;
    const double t = median_time(3, [&] { r = simulate(*ld.diagram, ld.spec.simulation); });
    std::printf("| %d | %.4g | %.2f |%s\n", n, t, 1e6 * t / n, r.complete ? "" : " (failed)");
    prev = t;
  }
  (void)prev;
  std::printf("\n");
}

// `p` with nothing at it: the sinks create their files new, never over an existing one.
std::filesystem::path fresh(const std::filesystem::path& p) {
  std::error_code ec;
  std::filesystem::remove(p, ec);
  return p;
}

// A sink that drops the rows (logging off still records t_start and t_final).
struct NullSink final : ResultSink {
  void write(const RowBlock&) override {}
};

// Runs `blocksim ARGS...` and returns (wall seconds, peak resident set in MiB).
std::pair<double, double> run_process(const std::vector<std::string>& args, const std::string& program = "") {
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

void results_streaming(const BlockRegistry& reg, bool quick) {
  std::printf("## 4. Results that stream\n\n");
  namespace fs = std::filesystem;
  const fs::path tmp = fs::temp_directory_path() / ("blocksim-bench-" + std::to_string(::getpid()));
  fs::create_directories(tmp);

  // (a) Figure 5 (as in section 1, with the shipped diagram's ten logged signals) on a
  // 1 ms grid: to HDF5 (on the writer thread), logging off, and the hand-written loop that
  // stores its state on the same grid. The same eight perturbed tolerances as section 1,
  // over the shipped 5 s and over 50 s: a 5 s run is 6 ms, of which a file's creation and
  // close and the writer thread's start and end are a tenth; over 50 s they are a
  // hundredth, and what is left is the cost per step.
  {
    LoadedDiagram d = fig5(reg, true, /*shipped_log=*/true);
    SimulationSettings s = d.spec.simulation;
    s.solver.rtol = 1e-6;
    const int K = 8;
    RunDescription desc;
    desc.diagram_name = d.spec.name;
    desc.diagram_file = "fig5";
    desc.diagram_text = d.spec.text;
    desc.settings = s;
    desc.formats = {"hdf5"};
    std::vector<double> log;
    double ratio_off[2] = {0, 0}, ratio_hand[2] = {0, 0};
    for (int len = 0; len < 2; ++len) {
      const double tf = len == 0 ? 5.0 : 50.0;
      const int reps = len == 0 ? (quick ? 3 : 9) : (quick ? 1 : 3);
      double t_h5 = 0, t_off = 0, t_hand = 0;
      long steps_h5 = 0, steps_off = 0, steps_hand = 0;
      for (int k = 0; k < K; ++k) {
        SimulationSettings sk = s;
        sk.t_final = tf;
        sk.solver.rtol = 1e-6 * (1.0 + 1e-6 * k);
        sk.output_interval = 1e-3;
        SimulationSettings off = sk;
        off.output_interval = sk.t_final;
        SimulationResult r_h5, r_off;
        RunStats h;
        // Alternating, so that a slow minute of the shared machine hits all three alike.
        std::vector<double> a, b, c;
        for (int rep = 0; rep < reps; ++rep) {
          a.push_back(time_once([&] {
            Hdf5Sink file(fresh(tmp / "bench.h5"), desc);
            WriterThread writer(file);  // as `blocksim run` writes: evaluation and I/O on a writer thread
            r_h5 = simulate(*d.diagram, sk, writer);
          }));
          b.push_back(time_once([&] {
            NullSink null;
            r_off = simulate(*d.diagram, off, null);
          }));
          c.push_back(time_once([&] { h = run_hand_written(sk.solver, 1e-3, log, tf); }));
        }
        t_h5 += median(a), t_off += median(b), t_hand += median(c);
        steps_h5 += r_h5.stats.steps, steps_off += r_off.stats.steps, steps_hand += h.steps;
      }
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
  {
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
    const auto marginal = [&](int v) {
      return (t[v][1] - t[v][0]) / static_cast<double>(steps[v][1] - steps[v][0]);
    };
    static const char* names[] = {"logging off", "1 ms rows, evaluated inline, dropped",
                                  "1 ms rows, writer thread, dropped", "1 ms rows, writer thread, HDF5",
                                  "the same, the solver's thread never evaluating rows"};
    for (int variant = 0; variant < kVariants; ++variant)
      std::printf("| %s | %.3f | %.3f | %.3f | %.2f |\n", names[variant], 1e3 * t[variant][0], 1e3 * t[variant][1],
                  1e6 * marginal(variant), marginal(variant) / marginal(0));
    std::printf("\nRows the solver's thread evaluated itself in the HDF5 runs (the writer 16 blocks behind): %zu of %zu\n\n",
                shared_rows, all_rows);
  }

  // When the writer cannot keep pace alone: the shipped 1e-4 s grid (50 k rows in 5 s) to
  // HDF5, with the solver's thread sharing the evaluation when 2 or 16 (the default) blocks
  // wait, or never. Alternating, as above.
  {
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
    std::printf("| the solver's thread evaluates rows when | run [ms] | rows it evaluated (last run) | / never |\n"
                "|---|---|---|---|\n");
    const double never = median(times[2]);
    static const char* labels[] = {"2 blocks wait", "16 blocks wait (the default)", "never"};
    for (int v = 0; v < kThresholds; ++v)
      std::printf("| %s | %.1f | %zu | %.2f |\n", labels[v], 1e3 * median(times[v]), shared[v], median(times[v]) / never);
    std::printf("\n");
  }

  // (b) CSV formatting on its own: the rows of the shipped figure-5 run (1e-4 s grid).
  {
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
    std::printf("CSV formatting: %zu rows x %d columns, %.1f MB in %.4g s: %.0f MB/s\n", r.rows(), w, bytes / 1e6, t, mbs);
    std::printf("Target: CSV writer formats >= 150 MB/s: %s (%.0f MB/s)\n\n", mbs >= 150 ? "MET" : "NOT MET", mbs);
  }

  // (c) Whole processes: the shipped figure-5 run (50 k rows) with each format against the
  // same run with logging off; then the peak memory of a 100 s run logging at 1e-4 s.
  {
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
    std::printf("Whole `blocksim run` of the shipped figure-5 diagram (5 s, 1e-4 s grid: 50 k rows), median of %d:\n\n", reps);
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
    std::printf("Target: --format hdf5 <= 3x logging off: %s (%.2f)\n\n", hdf5_ratio <= 3 ? "MET" : "NOT MET", hdf5_ratio);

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
                                      "--max-steps", "100000000"}).first;
    std::printf("| logging off | %.3g | %.1f |\n\n", t_off, peak());
    std::printf("Target: peak memory < 64 MiB with every format: %s (%.1f MiB)\n\n", worst < 64 ? "MET" : "NOT MET", worst);
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
}

std::string slurp_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void sweeps(const BlockRegistry& reg, bool quick) {
  std::printf("## 5. Sweeps\n\n");
  namespace fs = std::filesystem;
  const fs::path tmp = fs::temp_directory_path() / ("blocksim-bench-sweep-" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  const std::string src = BLOCKSIM_SOURCE_DIR;

  // (a) A 200-run Monte Carlo of figure 7 (estimator 49: random payload and friction),
  // metrics on a 1 ms grid, with 1 and 2 jobs, alternately, three times each.
  Diagnostics d;
  SweepSpec mc = read_sweep_spec(src + "/sweeps/fig7_monte_carlo_estimator49.json", d);
  if (!d.empty()) {
    std::printf("cannot read the sweep spec: %s\n", d.to_string("spec").c_str());
    return;
  }
  mc.samples = quick ? 60 : 200;
  SweepOptions opt;
  opt.diagram = src + "/diagrams/fig7_mismatch_estimator49.json";
  double best[3] = {0, 1e30, 1e30};
  long runs = 0;
  for (int rep = 0; rep < (quick ? 2 : 5); ++rep)
    for (int jobs : {1, 2}) {
      opt.jobs = jobs;
      opt.out = tmp / ("mc" + std::to_string(jobs));
      const auto t0 = Clock::now();
      const SweepOutcome o = run_sweep(mc, reg, opt);
      best[jobs] = std::min(best[jobs], seconds_since(t0));
      runs = o.runs_selected;
    }
  const bool same = slurp_file(tmp / "mc1" / "summary.csv") == slurp_file(tmp / "mc2" / "summary.csv");
  std::printf("Figure 7 Monte Carlo, %ld runs (best of %d each, alternating):\n\n", runs, quick ? 2 : 5);
  std::printf("| jobs | wall [s] | runs/s |\n|---|---|---|\n");
  for (int j : {1, 2}) std::printf("| %d | %.4g | %.1f |\n", j, best[j], runs / best[j]);
  const unsigned cores = std::thread::hardware_concurrency();
  std::printf("\nSpeed-up of --jobs 2: %.2fx on %u core(s) (target >= 1.8x on 2 cores: %s); summaries identical: %s\n\n",
              best[1] / best[2], cores, cores < 2 ? "cannot be shown on one core" : best[1] / best[2] >= 1.8 ? "MET" : "NOT MET",
              same ? "yes" : "NO");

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
  std::printf("| whole sweep (checks, loading, integration, metrics, summary files) | %.4g | %.3f |\n", sweep_best, 1e3 * sweep_best / 40);
  std::printf("| the runs themselves (timings.csv: load, integrate, metrics, row) | %.4g | %.3f |\n", runs_best, 1e3 * runs_best / 40);
  std::printf("| integration alone (diagrams built beforehand, same log, metrics sink) | %.4g | %.3f |\n", integ_best, 1e3 * integ_best / 40);
  std::printf("| loading alone (parse, overrides, build) | %.4g | %.3f |\n", load_best, 1e3 * load_best / 40);
  const double overhead = (runs_best - integ_best) / integ_best;
  std::printf("\nPer-run cost outside integration: %.1f %% of a run's integration (target < 10 %%: %s); once per sweep "
              "(checks, the summary files written at the start and the end): %.1f ms\n\n",
              100 * overhead, overhead < 0.10 ? "MET" : "NOT MET", 1e3 * (sweep_best - runs_best));
  std::error_code ec;
  fs::remove_all(tmp, ec);
}

// Evaluates one block as the engine does in a right-hand side: its derivatives and every
// output, at states and inputs prepared beforehand.
struct BlockBench {
  const Block& b;
  std::vector<std::unique_ptr<ScratchBase>> scratch;
  std::vector<ScratchBase*> ptrs;
  std::vector<Eigen::VectorXd> u;
  std::vector<InputSlot> slots;
  Eigen::VectorXi modes;
  explicit BlockBench(const Block& blk) : b(blk) {
    for (int i = 0; i < b.num_scratch(); ++i) {
      scratch.push_back(b.make_scratch(i));
      ptrs.push_back(scratch.back().get());
    }
    for (int i = 0; i < b.num_inputs(); ++i) u.push_back(Eigen::VectorXd::Constant(b.input_port(i).size, 1.5));
    for (auto& v : u) slots.push_back({v.data(), static_cast<int>(v.size())});
    modes = b.initial_modes();
  }
  // Sum of everything computed (kept, so that nothing is optimised away).
  double run(const std::vector<Eigen::VectorXd>& states) {
    Eigen::VectorXd xd(b.num_states()), y(8);
    double sum = 0;
    for (const auto& x : states) {
      const Context ctx(0.1, x.data(), static_cast<int>(x.size()), slots.data(), modes.data(),
                        static_cast<int>(modes.size()), ptrs.data());
      b.calc_derivatives(ctx, xd);
      sum += xd.sum();
      for (int p = 0; p < b.num_outputs(); ++p) {
        auto yp = y.head(b.output_port(p).size);
        b.calc_output(p, ctx, yp);
        sum += yp.sum();
      }
    }
    return sum;
  }
};

void equations_in_the_diagram(const BlockRegistry& reg, bool quick) {
  std::printf("== 6. Equations in the diagram: the figure-5 plant as an ode block against two_link_arm ==\n");
  const std::string dir = BLOCKSIM_SOURCE_DIR;
  nlohmann::json params;
  {
    std::ifstream in(dir + "/diagrams/fig5_ode_plant_estimator49.json");
    const nlohmann::json d = nlohmann::json::parse(in);
    for (const auto& b : d["blocks"])
      if (b.value("name", "") == "plant") params = b["params"];
  }
  const BlockPtr ode = reg.create("ode", params);
  const BlockPtr arm = reg.create("two_link_arm", nlohmann::json::object());
  std::vector<Eigen::VectorXd> states;
  for (int i = 0; i < 1000; ++i) {
    Eigen::VectorXd x(4);
    x << std::sin(0.1 * i), std::cos(0.37 * i), 0.5 * std::sin(0.05 * i), std::cos(0.11 * i);
    states.push_back(x);
  }
  BlockBench be(*ode), bc(*arm);
  const int reps = quick ? 20 : 200;  // x 1000 evaluations
  volatile double sink = 0;
  double t_ode = 1e9, t_arm = 1e9;
  for (int round = 0; round < 5; ++round) {  // interleaved, best of five
    auto t0 = Clock::now();
    for (int r = 0; r < reps; ++r) sink = sink + be.run(states);
    t_ode = std::min(t_ode, seconds_since(t0));
    t0 = Clock::now();
    for (int r = 0; r < reps; ++r) sink = sink + bc.run(states);
    t_arm = std::min(t_arm, seconds_since(t0));
  }
  const double n = 1000.0 * reps;
  std::printf("per evaluation (derivatives + the outputs y, qd, x): ode %.0f ns, two_link_arm %.0f ns: ratio %.2f "
              "(target <= 3: %s)\n",
              1e9 * t_ode / n, 1e9 * t_arm / n, t_ode / t_arm, t_ode / t_arm <= 3 ? "MET" : "NOT MET");
  // Whole runs of figure 5 (integration only, rows at 1e-2 s).
  auto run_time = [&](const std::string& file) {
    LoadedDiagram d = load_diagram(dir + "/" + file, reg);
    SimulationSettings s = d.spec.simulation;
    s.output_interval = 0.01;
    return median_time(quick ? 3 : 9, [&] { simulate(*d.diagram, s); });
  };
  const double w_ode = run_time("diagrams/fig5_ode_plant_estimator49.json");
  const double w_arm = run_time("diagrams/fig5_nmpc_estimator49.json");
  std::printf("figure 5, whole run (BDF rtol 1e-6): ode plant %.1f ms, C++ plant %.1f ms: ratio %.2f\n\n", 1e3 * w_ode,
              1e3 * w_arm, w_ode / w_arm);
}

// N second-order low-pass stages, natural frequencies 1 ... 1000 rad/s (repeating every
// 50 stages), each driven by the one before: stiff, block-bidiagonal.
std::string stiff_chain(int stages, double t_final) {
  std::string s = R"({"name": "stiff_chain", "blocks": [{"name": "src", "type": "sine", "params": {"omega": 6}})";
  for (int k = 0; k < stages; ++k) {
    const double w = std::pow(1000.0, double(k % 50) / 49.0), z = 0.7;
    char buf[256];
    std::snprintf(buf, sizeof buf, R"(, {"name": "s%d", "type": "state_space", "params": {"A": [[0, 1], [%.17g, %.17g]], "B": [[0], [%.17g]], "C": [[1, 0]]}})",
                  k, -w * w, -2 * z * w, w * w);
    s += buf;
  }
  s += R"(], "connections": [{"from": "src.y", "to": "s0.u"})";
  for (int k = 1; k < stages; ++k)
    s += R"(, {"from": "s)" + std::to_string(k - 1) + R"(.y", "to": "s)" + std::to_string(k) + R"(.u"})";
  s += R"(], "simulation": {"t_final": )" + std::to_string(t_final) + R"(, "output_interval": )" + std::to_string(t_final / 10) +
       R"(}, "log": ["s)" + std::to_string(stages - 1) + R"(.y"]})";
  return s;
}

void jacobians(const BlockRegistry& reg, bool quick) {
  std::printf("## 7. Jacobians: assembled from the blocks, dense and KLU\n\n");
  const LoadedDiagram d = load_diagram_text(stiff_chain(500, 2.0), reg, "stiff_chain");
  SimulationSettings s = d.spec.simulation;
  std::printf("Stiff chain of 500 state_space stages (1000 states), BDF rtol 1e-6, 2 s:\n\n");
  std::printf("| Jacobian | linear solver | steps | RHS evals | Jacobians | wall [s] | ratio to dq + dense |\n|---|---|---|---|---|---|---|\n");
  struct Config {
    const char* jac;
    const char* ls;
  };
  double base = 0, klu = 0;
  Eigen::VectorXd x_dense;
  for (const Config c : {Config{"dq", "dense"}, Config{"analytic", "dense"}, Config{"analytic", "auto"}}) {
    s.solver.jacobian = c.jac;
    s.solver.linear_solver = c.ls;
    SimulationResult r;
    const double w = median_time(quick ? 1 : 3, [&] { r = simulate(*d.diagram, s); });
    if (!r.complete) std::printf("(run failed: %s)\n", r.failure.c_str());
    if (base == 0) base = w;
    if (std::string(c.ls) == "auto") klu = w;
    std::printf("| %s | %s | %ld | %ld | %ld | %.3f | %.2f |\n", c.jac, r.stats.linear_solver.c_str(), r.stats.steps,
                r.stats.rhs_evals + r.stats.rhs_evals_jac, r.stats.jac_evals, w, base / w);
  }
  std::printf("\nTarget: defaults (analytic, KLU chosen automatically) >= 10x faster than dq + dense: %s (%.1fx)\n\n",
              base / klu >= 10 ? "MET" : "NOT MET", base / klu);

  // One assembled Jacobian against one difference Jacobian (N right-hand sides).
  RunContext ctx(*d.diagram);
  const int n = d.diagram->size();
  Eigen::VectorXd x(n), xd(n);
  d.diagram->initial_state(x);
  for (int i = 0; i < n; ++i) x[i] = std::sin(0.37 * i);
  std::vector<double> values(static_cast<std::size_t>(ctx.jacobian_pattern().nnz()));
  const int reps = quick ? 20 : 200;
  const double tj = median_time(5, [&] {
    for (int i = 0; i < reps; ++i) ctx.jacobian(0.1, x.data(), nullptr, values.data());
  }) / reps;
  const double tf = median_time(5, [&] {
    for (int i = 0; i < n; ++i) ctx.rhs(0.1, x.data(), xd.data());
  });
  std::printf("One assembled Jacobian %.1f us, one difference Jacobian (%d RHS) %.1f us: ratio %.4f\n", 1e6 * tj, n, 1e6 * tf, tj / tf);
  std::printf("Target: assembled <= 0.1 of a difference Jacobian: %s\n\n", tj / tf <= 0.1 ? "MET" : "NOT MET");

  // KLU at 1000, 10 000, 100 000 states: cost per step, and per step and state (linear
  // cost keeps the latter flat; every step touches every state, so per step alone grows
  // 2x per 2x in N at best).
  std::printf("| states | steps | Jacobians | wall [s] | per step [ms] | per step and state [us] | its growth per 2x in N |\n|---|---|---|---|---|---|---|\n");
  double prev = 0, worst = 0;
  int prev_n = 0;
  for (int stages : {500, 5000, 50000}) {
    if (quick && stages > 5000) break;
    const LoadedDiagram big = load_diagram_text(stiff_chain(stages, 0.5), reg, "stiff_chain");
    SimulationSettings bs = big.spec.simulation;
    SimulationResult r;
    const double w = median_time(1, [&] { r = simulate(*big.diagram, bs); });
    const int states = 2 * stages;
    const double per = w / std::max<long>(1, r.stats.steps) / states;
    std::printf("| %d | %ld | %ld | %.3f | %.3f | %.4f |", states, r.stats.steps, r.stats.jac_evals, w, 1e3 * per * states, 1e6 * per);
    if (prev > 0) {
      const double per2x = std::pow(per / prev, std::log(2.0) / std::log(double(states) / prev_n));
      worst = std::max(worst, per2x);
      std::printf(" %.2f |\n", per2x);
    } else {
      std::printf(" |\n");
    }
    if (!r.complete) std::printf("(run failed: %s)\n", r.failure.c_str());
    prev = per;
    prev_n = states;
  }
  std::printf("\nTarget: the cost per step and state grows at most 1.3x per 2x in N: %s (worst %.2f)\n\n", worst <= 1.3 ? "MET" : "NOT MET", worst);
}

// Where the paper's loop spends its time: the right-hand side, the Jacobian, the linear
// solver's factorisations and solves, and the rest (the solver's own work, events, output),
// measured by the integrator's profile (SolverSettings::profile) in the same runs.
void time_shares(const BlockRegistry& reg, bool quick) {
  std::printf("## 8. Figures 5 and 7 and the UR5 loop: where the time goes (profiled runs, rows at 1e-2 s)\n\n");
  std::printf("| diagram | solver | Jacobian | steps | RHS evals | Jacobians | Newton matrices | Newton failures | wall [ms] "
              "| RHS | Jacobian | LU | solves | zero crossings | rest |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const char* file : {"diagrams/fig5_nmpc_estimator49.json", "diagrams/fig7_mismatch_estimator49.json",
                           "diagrams/arm6_nmpc_estimator49.json"}) {
    const LoadedDiagram d = load_diagram(std::string(BLOCKSIM_SOURCE_DIR) + "/" + file, reg);
    struct Config {
      const char* method;
      const char* jac;
      int predictor;
    };
    for (const Config c : {Config{"bdf", "analytic", 0}, Config{"bdf", "dq", 0}, Config{"dirk", "analytic", 0},
                           Config{"dirk", "dq", 0}, Config{"dirk", "analytic", 1}}) {
        const char* method = c.method;
        const char* jac = c.jac;
        SimulationSettings s = d.spec.simulation;
        s.output_interval = 0.01;
        s.solver.method = method;
        s.solver.jacobian = jac;
        s.solver.predictor = c.predictor;
        s.solver.profile = true;
        SimulationResult r;
        double best = 1e9;
        SolverStats st;
        for (int k = 0; k < (quick ? 1 : 5); ++k) {  // the fastest of five, with its profile
          r = simulate(*d.diagram, s);
          if (r.wall_time < best) best = r.wall_time, st = r.stats;
        }
        // A difference Jacobian is right-hand sides: their share of the RHS time.
        const long rhs_all = st.rhs_evals + st.rhs_evals_jac;
        const double rhs_jac = rhs_all > 0 ? st.time_rhs_s * double(st.rhs_evals_jac) / double(rhs_all) : 0.0;
        const double t_jac = st.time_jacobian_s + rhs_jac, t_rhs = st.time_rhs_s - rhs_jac;
        const double rest = best - t_rhs - t_jac - st.time_linear_setup_s - st.time_linear_solve_s - st.time_roots_s;
        auto pc = [&](double v) { return 100.0 * v / best; };
        std::printf("| %s | %s | %s | %ld | %ld | %ld | %ld | %ld | %.1f | %.0f %% | %.0f %% | %.0f %% | %.0f %% | %.0f %% | %.0f %% |\n",
                    d.spec.name.c_str(), c.predictor ? "dirk predictor=1" : method, jac, st.steps, rhs_all, st.jac_evals, st.linear_setups,
                    st.nonlin_conv_fails, 1e3 * best, pc(t_rhs), pc(t_jac), pc(st.time_linear_setup_s),
                    pc(st.time_linear_solve_s), pc(st.time_roots_s), pc(rest));
        if (!r.complete) std::printf("(run failed: %s)\n", r.failure.c_str());
      }
  }
  std::printf("\n(dq: the Jacobian's share is its right-hand sides' share of the RHS time.)\n\n");
}

// A serial chain of n links for section 9: joints alternating about z and y (so gravity
// loads every other one), 0.15 m links, masses falling from 3 kg towards the tip.
std::string chain_urdf(int n) {
  std::ostringstream o;
  o << "<robot name=\"chain" << n << "\"><link name=\"base\"/>";
  for (int i = 1; i <= n; ++i) {
    const double m = 3.0 * std::pow(0.9, i - 1), l = 0.15;
    o << "<joint name=\"j" << i << "\" type=\"revolute\"><parent link=\"" << (i == 1 ? std::string("base") : "l" + std::to_string(i - 1))
      << "\"/><child link=\"l" << i << "\"/><origin xyz=\"" << (i == 1 ? 0.0 : l) << " 0 0\"/><axis xyz=\""
      << (i % 2 ? "0 0 1" : "0 1 0") << "\"/><limit lower=\"-3\" upper=\"3\" effort=\"1000\" velocity=\"10\"/></joint>"
      << "<link name=\"l" << i << "\"><inertial><origin xyz=\"" << l / 2 << " 0 0\"/><mass value=\"" << m
      << "\"/><inertia ixx=\"" << m * 1e-3 << "\" iyy=\"" << m * l * l / 12 << "\" izz=\"" << m * l * l / 12
      << "\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial></link>";
  }
  o << "</robot>";
  return o.str();
}

// The UR5 loop (diagrams/arm6_nmpc_estimator49.json) on another URDF of n joints: every
// n-sized parameter rebuilt (the estimator's inertia-scaled gain needs none).
nlohmann::json arm_loop(const std::string& urdf, int n) {
  std::ifstream in(std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/arm6_nmpc_estimator49.json");
  nlohmann::json d = nlohmann::json::parse(in);
  const nlohmann::json model = {{"type", "urdf"}, {"file", urdf}};
  auto vec = [n](double v) { return std::vector<double>(static_cast<std::size_t>(n), v); };
  const std::vector<double> effort = vec(1e4);
  for (auto& b : d["blocks"]) {
    const std::string name = b["name"];
    auto& p = b["params"];
    if (p.contains("model")) p["model"] = model;
    if (name == "ref") p["a"] = vec(0.2), p["w"] = vec(1.0);
    if (name == "disturbance") p["values"] = {vec(1.0), vec(0.0)}, p["initial"] = vec(0.0);
    if (name == "observer") p["x_hat0"] = 0.0;
    if (name == "saturation") p["lower"] = vec(-1e4), p["upper"] = effort;
    if (name == "tracking_error") p["size"] = n;
  }
  d.erase("plots");
  return d;
}

void arms_against_n(const BlockRegistry& reg, bool quick) {
  std::printf("## 9. Arms from URDF: the figure-5 loop (NMPC + observer + estimator 49) against n\n\n");
  const std::string dir = BLOCKSIM_SOURCE_DIR;
  const std::string chain = (std::filesystem::temp_directory_path() / "blocksim_bench_chain20.urdf").string();
  std::ofstream(chain) << chain_urdf(20);
  struct Case {
    std::string label;
    LoadedDiagram d;
  };
  std::vector<Case> cases;
  auto file = [&](const std::string& label, const std::string& f) {
    cases.push_back({label, load_diagram(dir + "/diagrams/" + f, reg)});
  };
  file("n = 2, two_link (hand-written), figure 5", "fig5_nmpc_estimator49.json");
  file("n = 2, the same arm from URDF (KDL)", "fig5_urdf_estimator49.json");
  file("n = 6, UR5", "arm6_nmpc_estimator49.json");
  file("n = 7, Panda", "arm7_nmpc_estimator49.json");
  cases.push_back({"n = 20, generated chain", load_diagram_text(arm_loop(chain, 20).dump(), reg, chain + ".json")});
  std::printf("| arm | states | one RHS [us] | RHS / two-link's | steps | RHS evals | Jacobians | 5 s run [ms] | run / two-link's |\n"
              "|---|---|---|---|---|---|---|---|---|\n");
  double rhs0 = 0, run0 = 0;
  for (auto& c : cases) {
    const CompiledDiagram& g = *c.d.diagram;
    RunContext ctx(g);
    ctx.reset();
    Eigen::VectorXd x(g.size()), f(g.size());
    g.initial_state(x);
    const int reps = quick ? 2000 : 20000;
    double best_rhs = 1e9;
    for (int k = 0; k < 5; ++k) {
      const auto t0 = Clock::now();
      for (int i = 0; i < reps; ++i) {
        x[0] += 1e-9;
        ctx.rhs(0.1, x.data(), f.data());
      }
      best_rhs = std::min(best_rhs, seconds_since(t0) / reps);
    }
    SimulationSettings s = c.d.spec.simulation;
    s.output_interval = 0.01;
    double best = 1e9;
    SimulationResult r;
    for (int k = 0; k < (quick ? 1 : 5); ++k) {
      r = simulate(g, s);
      best = std::min(best, r.wall_time);
    }
    if (rhs0 == 0) rhs0 = best_rhs, run0 = best;
    std::printf("| %s | %d | %.2f | %.1fx | %ld | %ld | %ld | %.1f | %.1fx |\n", c.label.c_str(), g.size(), 1e6 * best_rhs,
                best_rhs / rhs0, r.stats.steps, r.rhs_evals, r.stats.jac_evals, 1e3 * best, best / run0);
    if (!r.complete) std::printf("(run failed: %s)\n", r.failure.c_str());
  }
  std::printf("\n(The two-link runs log at 1e-2 s like the others; target: the 6-DoF loop's 5 s run at most 10x "
              "the two-link loop's, same solver settings.)\n\n");
  std::error_code ec;
  std::filesystem::remove(chain, ec);
}

// 10. Discrete time: figure 5 with the torque held every Ts = 1e-4 s (a zero-order hold
// before the plant: 49 997 sample hits, each an integrator restart), and with the whole
// controller sampled (a sampled subsystem: only the plant continuous), with BDF, Adams and
// RK4 at dt = Ts, against the continuous loop with BDF; the runs alternate, median.
void sampled_loops(const BlockRegistry& reg, bool quick) {
  std::printf("## 10. Discrete time: figure 5 with the torque held every 1e-4 s\n\n");
  const std::string dir = std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/";
  LoadedDiagram cont = load_diagram(dir + "fig5_nmpc_estimator49.json", reg);
  LoadedDiagram held = load_diagram(dir + "fig5_zoh_torque_estimator49.json", reg);
  LoadedDiagram sampled = load_diagram(dir + "fig5_sampled_estimator49.json", reg);
  struct Variant {
    const char* name;
    LoadedDiagram* d;
    const char* method;
  };
  const Variant variants[] = {{"continuous loop, bdf rtol 1e-6", &cont, "bdf"},
                              {"held torque, bdf rtol 1e-6", &held, "bdf"},
                              {"held torque, adams rtol 1e-6", &held, "adams"},
                              {"held torque, rk4 dt = 1e-4", &held, "rk4"},
                              {"sampled controller (rk4 inside), plant bdf rtol 1e-6", &sampled, "bdf"},
                              {"sampled controller (rk4 inside), plant adams rtol 1e-6", &sampled, "adams"},
                              {"sampled controller (rk4 inside), plant rk4 dt = 1e-4", &sampled, "rk4"}};
  const int reps = quick ? 3 : 7;
  std::vector<std::vector<double>> times(std::size(variants));
  std::vector<SimulationResult> last(std::size(variants));
  for (int rep = 0; rep < reps; ++rep)
    for (std::size_t v = 0; v < std::size(variants); ++v) {
      SimulationSettings s = variants[v].d->spec.simulation;
      s.solver.method = variants[v].method;
      s.solver.rtol = 1e-6;
      s.solver.dt = 1e-4;
      s.output_interval = 1e-3;
      times[v].push_back(time_once([&] {
        NullSink null;
        last[v] = simulate(*variants[v].d->diagram, s, null);
      }));
    }
  std::printf("| run | steps | Jacobians | sample hits | wall [s] | / continuous |\n|---|---|---|---|---|---|\n");
  double base = 0;
  for (std::size_t v = 0; v < std::size(variants); ++v) {
    const double t = median(times[v]);
    if (v == 0) base = t;
    const SimulationResult& r = last[v];
    std::printf("| %s | %ld | %ld | %ld | %.4g | %.1f |%s\n", variants[v].name, r.stats.steps, r.stats.jac_evals,
                r.sample_hits, t, t / base, r.complete ? "" : " (failed)");
  }
  std::printf("\n");
}

}  // namespace

// Section 11: the targets of the optimised SUNDIALS build, each a ratio measured in this
// run against the hand-written loop integrated by the same library (the one this program
// links: see the first line printed). `baseline` is a blocksim program built against
// another SUNDIALS (Debian's, -DBLOCKSIM_SUNDIALS=system) for the last comparison.
void solver_at_full_speed(const BlockRegistry& reg, bool quick, const std::string& baseline) {
  std::printf("## 11. The solver at full speed\n\n");
  namespace fs = std::filesystem;
  const fs::path tmp = fs::temp_directory_path() / ("blocksim-bench-speed-" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  const std::string src = BLOCKSIM_SOURCE_DIR;
  LoadedDiagram d = fig5(reg, true, /*shipped_log=*/true);
  const int K = 8;  // perturbed tolerances, as in sections 1 and 4
  // Engine and hand-written loop over the same tolerances, alternating run by run; the
  // engine's rows go to `sink_for` (nullptr: logging off).
  auto per_step_ratio = [&](double out_dt, double tf, int reps, bool hdf5) {
    double t_e = 0, t_h = 0;
    long s_e = 0, s_h = 0;
    std::vector<double> log;
    RunDescription desc;
    desc.diagram_name = d.spec.name;
    desc.diagram_text = d.spec.text;
    desc.formats = {"hdf5"};
    for (int k = 0; k < K; ++k) {
      SimulationSettings sk = d.spec.simulation;
      sk.solver.rtol = 1e-6 * (1.0 + 1e-6 * k);
      sk.t_final = tf;
      sk.output_interval = out_dt;
      desc.settings = sk;
      SimulationResult r;
      RunStats h;
      std::vector<double> a, b;
      for (int rep = 0; rep < reps; ++rep) {
        a.push_back(time_once([&] {
          if (hdf5) {
            Hdf5Sink file(tmp / ("speed" + std::to_string(rep) + ".h5"), desc);
            WriterThread writer(file);
            r = simulate(*d.diagram, sk, writer);
          } else {
            NullSink null;
            r = simulate(*d.diagram, sk, null);
          }
        }));
        std::error_code ec;
        fs::remove(tmp / ("speed" + std::to_string(rep) + ".h5"), ec);
        b.push_back(time_once([&] { h = run_hand_written(sk.solver, out_dt, log, tf); }));
      }
      t_e += median(a), t_h += median(b);
      s_e += r.stats.steps, s_h += h.steps;
    }
    std::printf("| %s, %.0f s | %ld | %ld | %.3f | %.3f | %.2f |\n", hdf5 ? "rows every 1e-3 s to HDF5" : "rows every 0.5 s",
                tf, s_e, s_h, 1e6 * t_e / s_e, 1e6 * t_h / s_h, (t_e / s_e) / (t_h / s_h));
    return (t_e / s_e) / (t_h / s_h);
  };
  std::printf("Figure 5 (estimator 49, BDF, rtol 1e-6 perturbed %d ways, median of runs alternating):\n\n", K);
  std::printf("| engine | steps | hand-written steps | engine per step [us] | hand-written per step [us] | ratio |\n"
              "|---|---|---|---|---|---|\n");
  const double integ = per_step_ratio(0.5, 50.0, quick ? 1 : 5, false);
  const double h5 = per_step_ratio(1e-3, 50.0, quick ? 1 : 5, true);
  std::printf("\nTarget: integration alone <= 1.1x the hand-written loop per step: %s (%.2f)\n", integ <= 1.1 ? "MET" : "NOT MET", integ);
  std::printf("Target: rows every 1e-3 s to HDF5 <= 1.25x the hand-written loop per step: %s (%.2f)\n\n",
              h5 <= 1.25 ? "MET" : "NOT MET", h5);

  // A whole `blocksim run` process of the shipped figure 5 (5 s, 1e-4 s rows to CSV, as
  // shipped) against its integration in this process: the same diagram and settings, the
  // same rows written to a CSV file by the writer thread, without the process's start,
  // loading and results folder. Logging off is printed beside it.
  const std::string file = src + "/diagrams/fig5_nmpc_estimator49.json";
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
  std::printf("Whole `blocksim run` of the shipped figure-5 diagram (50 k rows to CSV; median of %d, alternating): %.4g s; "
              "its integration with the same rows to CSV in this process: %.4g s (logging off: %.4g s)\n",
              reps, median(whole), median(integration), median(off_times));
  std::printf("Target: a whole run <= 2x its integration: %s (%.2f)\n\n", proc <= 2 ? "MET" : "NOT MET", proc);

  // 100 runs of the figure-7 Monte Carlo, --jobs 1 against --jobs 2, alternating.
  Diagnostics diags;
  SweepSpec mc = read_sweep_spec(src + "/sweeps/fig7_monte_carlo_estimator49.json", diags);
  mc.samples = quick ? 40 : 100;
  SweepOptions opt;
  opt.diagram = src + "/diagrams/fig7_mismatch_estimator49.json";
  double best[3] = {0, 1e30, 1e30};
  for (int rep = 0; rep < (quick ? 1 : 3); ++rep)
    for (int jobs : {1, 2}) {
      opt.jobs = jobs;
      opt.out = tmp / ("mc" + std::to_string(jobs) + "-" + std::to_string(rep));
      best[jobs] = std::min(best[jobs], time_once([&] { run_sweep(mc, reg, opt); }));
    }
  const unsigned cores = std::thread::hardware_concurrency();
  std::printf("Figure 7 Monte Carlo, %ld runs (best of %d): --jobs 1 %.4g s, --jobs 2 %.4g s: %.2fx on %u core(s)\n",
              mc.samples, quick ? 1 : 3, best[1], best[2], best[1] / best[2], cores);
  std::printf("Target: --jobs 2 >= 1.8x faster than --jobs 1: %s (%.2f)\n\n",
              cores < 2 ? "cannot be shown on one core" : best[1] / best[2] >= 1.8 ? "MET" : "NOT MET", best[1] / best[2]);

  // The same run with a blocksim built against another SUNDIALS.
  if (baseline.empty() || !fs::exists(baseline)) {
    std::printf("Against a blocksim linked with Debian's SUNDIALS: not measured (give --baseline PATH to a blocksim built "
                "with -DBLOCKSIM_SUNDIALS=system, e.g. build-system/blocksim from scripts/bench_baseline.sh)\n\n");
  } else {
    // The same runs with either library: the run's own time (stats.json's wall_time_s:
    // integration and logging, not the process's start or loading) with rows every 0.5 s
    // (the integration) and every 1e-3 s to HDF5, and the whole process of the shipped run
    // (1e-4 s rows to CSV), alternating run by run.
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
    std::vector<Variant> variants = {
        {"figure 5, rows every 0.5 s (the integration): the run", {"--output-interval", "0.5", "--format", "csv"}, false, {}, {}},
        {"figure 5, rows every 1e-3 s to HDF5: the run", {"--output-interval", "1e-3", "--format", "hdf5"}, false, {}, {}},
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
      std::printf("| %s | %.4g | %.4g | %.2f |\n", v.what, median(v.ours), median(v.theirs), median(v.theirs) / median(v.ours));
    const double speedup = median(variants[0].theirs) / median(variants[0].ours);
    std::printf("\nsignals.csv the same bytes with both libraries: %s\n", same ? "yes" : "NO");
    std::printf("Target: figure 5's run (its integration) >= 2x faster than with Debian's SUNDIALS: %s (%.2f)\n\n",
                speedup >= 2 ? "MET" : "NOT MET", speedup);
  }
  std::error_code ec;
  fs::remove_all(tmp, ec);
}

int main(int argc, char** argv) {
  bool quick = false;
  int only = 0;  // --section N runs section N alone
  std::string baseline;  // --baseline: a blocksim built against Debian's SUNDIALS (section 11)
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) quick = true;
    else if (std::strcmp(argv[i], "--section") == 0 && i + 1 < argc) only = std::atoi(argv[++i]);
    else if (std::strcmp(argv[i], "--baseline") == 0 && i + 1 < argc) baseline = argv[++i];
    else {
      std::fprintf(stderr, "usage: blocksim_bench [--quick] [--section 1-11] [--baseline PATH/TO/blocksim]\n");
      return 2;
    }
  }
  std::printf("SUNDIALS: %s\n\n", BLOCKSIM_SUNDIALS_USED);
  BlockRegistry reg;
  register_standard_blocks(reg);
  if (!only || only == 1) engine_overhead(reg, quick ? 3 : 15);
  if (!only || only == 2) chain_scaling(reg, quick);
  if (!only || only == 3) {
    tolerance_scaling(reg);
    switching_scaling(reg, quick);
  }
  if (!only || only == 4) results_streaming(reg, quick);
  if (!only || only == 5) sweeps(reg, quick);
  if (!only || only == 6) equations_in_the_diagram(reg, quick);
  if (!only || only == 7) jacobians(reg, quick);
  if (!only || only == 8) time_shares(reg, quick);
  if (!only || only == 9) arms_against_n(reg, quick);
  if (!only || only == 10) sampled_loops(reg, quick);
  if (!only || only == 11) solver_at_full_speed(reg, quick, baseline);
  return 0;
}
