// Section 1: the figure-5 loop through the engine against the same equations written by
// hand as one monolithic right-hand side, both integrated by the same CVODE configuration.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"

#include "framework/solve/run_context.hpp"

namespace blocksim::bench {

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
  std::printf("| %d runs, median of %d each [s] | %.4g | %.4g | %.2f |\n", K, reps, t_engine, t_hand,
              t_engine / t_hand);
  std::printf("| steps in the %d runs | %ld | %ld | %.2f |\n", K, steps_e, steps_h, double(steps_e) / steps_h);
  std::printf("| RHS evaluations in the %d runs | %ld | %ld | %.2f |\n", K, rhs_e, rhs_h, double(rhs_e) / rhs_h);
  std::printf("| time per step [us] | %.3f | %.3f | %.2f |\n\n", 1e6 * t_engine / steps_e, 1e6 * t_hand / steps_h,
              per_step);
  std::printf("RHS agreement at t = 4.5 s: max relative difference %.2g.\n", rhs_diff);
  std::printf("Target: engine <= 1.3x the hand-written loop per step of the same solver: %s (%.2f)\n\n",
              per_step <= 1.3 ? "MET" : "NOT MET", per_step);
}

}  // namespace blocksim::bench
