// Section 7: Jacobians: a stiff chain of two-state stages with CVODE's differences and the
// dense solver, the assembled Jacobian dense and with KLU, and KLU at 10 000 and 100 000 states.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"

namespace blocksim::bench {

// N second-order low-pass stages, natural frequencies 1 ... 1000 rad/s (repeating every
// 50 stages), each driven by the one before: stiff, block-bidiagonal.
std::string stiff_chain(int stages, double t_final) {
  std::string s = R"({"name": "stiff_chain", "blocks": [{"name": "src", "type": "sine", "params": {"omega": 6}})";
  for (int k = 0; k < stages; ++k) {
    const double w = std::pow(1000.0, double(k % 50) / 49.0), z = 0.7;
    char buf[256];
    std::snprintf(
        buf, sizeof buf,
        R"(, {"name": "s%d", "type": "state_space", "params": {"A": [[0, 1], [%.17g, %.17g]], "B": [[0], [%.17g]], "C": [[1, 0]]}})",
        k, -w * w, -2 * z * w, w * w);
    s += buf;
  }
  s += R"(], "connections": [{"from": "src.y", "to": "s0.u"})";
  for (int k = 1; k < stages; ++k)
    s += R"(, {"from": "s)" + std::to_string(k - 1) + R"(.y", "to": "s)" + std::to_string(k) + R"(.u"})";
  s += R"(], "simulation": {"t_final": )" + std::to_string(t_final) + R"(, "output_interval": )" +
       std::to_string(t_final / 10) + R"(}, "log": ["s)" + std::to_string(stages - 1) + R"(.y"]})";
  return s;
}

void jacobians(const BlockRegistry& reg, bool quick) {
  std::printf("## 7. Jacobians: assembled from the blocks, dense and KLU\n\n");
  const LoadedDiagram d = load_diagram_text(stiff_chain(500, 2.0), reg, "stiff_chain");
  SimulationSettings s = d.spec.simulation;
  std::printf("Stiff chain of 500 state_space stages (1000 states), BDF rtol 1e-6, 2 s:\n\n");
  std::printf(
      "| Jacobian | linear solver | steps | RHS evals | Jacobians | wall [s] | ratio to dq + dense "
      "|\n|---|---|---|---|---|---|---|\n");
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
  const double tj = median_time(5,
                                [&] {
                                  for (int i = 0; i < reps; ++i) ctx.jacobian(0.1, x.data(), nullptr, values.data());
                                }) /
                    reps;
  const double tf = median_time(5, [&] {
    for (int i = 0; i < n; ++i) ctx.rhs(0.1, x.data(), xd.data());
  });
  std::printf("One assembled Jacobian %.1f us, one difference Jacobian (%d RHS) %.1f us: ratio %.4f\n", 1e6 * tj, n,
              1e6 * tf, tj / tf);
  std::printf("Target: assembled <= 0.1 of a difference Jacobian: %s\n\n", tj / tf <= 0.1 ? "MET" : "NOT MET");

  // KLU at 1000, 10 000, 100 000 states: cost per step, and per step and state (linear
  // cost keeps the latter flat; every step touches every state, so per step alone grows
  // 2x per 2x in N at best).
  std::printf(
      "| states | steps | Jacobians | wall [s] | per step [ms] | per step and state [us] | its growth per 2x in N "
      "|\n|---|---|---|---|---|---|---|\n");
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
    std::printf("| %d | %ld | %ld | %.3f | %.3f | %.4f |", states, r.stats.steps, r.stats.jac_evals, w,
                1e3 * per * states, 1e6 * per);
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
  std::printf("\nTarget: the cost per step and state grows at most 1.3x per 2x in N: %s (worst %.2f)\n\n",
              worst <= 1.3 ? "MET" : "NOT MET", worst);
}

}  // namespace blocksim::bench
