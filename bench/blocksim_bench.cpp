// blocksim benchmarks (see bench/README.md):
//  1. engine overhead: the figure-5 loop through the engine against the same equations
//     written by hand as one monolithic right-hand side, both integrated by the same CVODE
//     configuration (blocksim's own CVODE integrator: BDF, rtol 1e-6, dense);
//  2. scaling with diagram size: a chain of N gain blocks, N = 10 ... 10 000;
//  3. scaling with solver work: BDF at rtol 1e-4 ... 1e-10 on figure 5.
// Usage: blocksim_bench [--quick]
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
#include <vector>

#include "blocks/standard_blocks.hpp"
#include "framework/diagram_loader.hpp"
#include "framework/integrator.hpp"
#include "framework/simulator.hpp"

using namespace blocksim;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

template <class F>
double median_time(int reps, F&& f) {
  std::vector<double> ts;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = Clock::now();
    f();
    ts.push_back(seconds_since(t0));
  }
  std::sort(ts.begin(), ts.end());
  return ts[ts.size() / 2];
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

// The same segments (breakpoints 0.5 s and 4 s) and output grid the engine uses.
RunStats run_hand_written(const SolverSettings& s, double out_dt, std::vector<double>& log) {
  HandWrittenFig5 sys;
  auto integ = make_cvode_integrator(s, sys);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(10);
  x[4] = x[5] = g_xhat0;
  log.clear();
  const double seg[4] = {0.0, 0.5, 4.0, 5.0};
  const double bval[3] = {0.0, 10.0, 0.0};
  long k = 1;
  for (int i = 0; i < 3; ++i) {
    sys.b = bval[i];
    integ->start(seg[i], x, seg[i + 1]);
    for (; k * out_dt < seg[i + 1] - 1e-12; ++k) {
      integ->advance(k * out_dt, x);
      log.push_back(x[0]);
      log.push_back(x[1]);
    }
    integ->advance(seg[i + 1], x);
    log.push_back(x[0]);
    log.push_back(x[1]);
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
LoadedDiagram fig5(const BlockRegistry& reg, bool peaking = true) {
  nlohmann::json d = nlohmann::json::parse(read(std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_nmpc_estimator49.json"));
  // The controller is a subsystem file; the diagram is loaded from text, so its path is
  // made absolute, and its saturation's zero crossings are switched off.
  for (auto& b : d["blocks"])
    if (b.contains("subsystem")) {
      b["subsystem"] = std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/" + b["subsystem"].get<std::string>();
      b["params"]["saturation_events"] = false;
    }
  d["log"] = {"plant.y"};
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

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  BlockRegistry reg;
  register_standard_blocks(reg);
  engine_overhead(reg, quick ? 3 : 15);
  chain_scaling(reg, quick);
  tolerance_scaling(reg);
  return 0;
}
