// Section 8: where figures 5 and 7 spend their time (profiled runs).
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"

namespace blocksim::bench {

// Where the paper's loop spends its time: the right-hand side, the Jacobian, the linear
// solver's factorisations and solves, and the rest (the solver's own work, events, output),
// measured by the integrator's profile (SolverSettings::profile) in the same runs.
void time_shares(const BlockRegistry& reg, bool quick) {
  std::printf("## 8. Figures 5 and 7 and the UR5 loop: where the time goes (profiled runs, rows at 1e-2 s)\n\n");
  std::printf(
      "| diagram | solver | Jacobian | steps | RHS evals | Jacobians | Newton matrices | Newton failures | wall [ms] "
      "| RHS | Jacobian | LU | solves | zero crossings | rest "
      "|\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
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
      std::printf(
          "| %s | %s | %s | %ld | %ld | %ld | %ld | %ld | %.1f | %.0f %% | %.0f %% | %.0f %% | %.0f %% | %.0f %% | "
          "%.0f %% |\n",
          d.spec.name.c_str(), c.predictor ? "dirk predictor=1" : method, jac, st.steps, rhs_all, st.jac_evals,
          st.linear_setups, st.nonlin_conv_fails, 1e3 * best, pc(t_rhs), pc(t_jac), pc(st.time_linear_setup_s),
          pc(st.time_linear_solve_s), pc(st.time_roots_s), pc(rest));
      if (!r.complete) std::printf("(run failed: %s)\n", r.failure.c_str());
    }
  }
  std::printf("\n(dq: the Jacobian's share is its right-hand sides' share of the RHS time.)\n\n");
}

}  // namespace blocksim::bench
