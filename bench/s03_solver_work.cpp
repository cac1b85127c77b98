// Section 3: scaling with solver work: BDF at rtol 1e-4 ... 1e-10 on figure 5, and a source
// with N switching times.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"

#include <nlohmann/json.hpp>

namespace blocksim::bench {

void tolerance_scaling(const BlockRegistry& reg) {
  std::printf("## 3. Scaling with solver work: BDF on figure 5\n\n");
  LoadedDiagram d = fig5(reg);
  SimulationSettings s = d.spec.simulation;
  s.solver.rtol = 1e-12;
  s.solver.atol = 1e-14;
  const SimulationResult ref = simulate(*d.diagram, s);
  std::printf(
      "| rtol | steps | RHS evals | Jacobians | wall [s] | max error of q vs rtol 1e-12 [rad] "
      "|\n|---|---|---|---|---|---|\n");
  for (double rtol : {1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10}) {
    s.solver.rtol = rtol;
    s.solver.atol = 1e-3 * rtol;
    SimulationResult r;
    const double t = median_time(3, [&] { r = simulate(*d.diagram, s); });
    double err = 0;
    for (std::size_t i = 0; i < std::min(r.values.size(), ref.values.size()); ++i)
      err = std::max(err, std::abs(r.values[i] - ref.values[i]));
    std::printf("| %.0e | %ld | %ld | %ld | %.4g | %.3g%s |\n", rtol, r.stats.steps, r.rhs_evals, r.stats.jac_evals, t,
                err, r.complete ? "" : " (failed)");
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
                        {"blocks",
                         {{{"name", "src"},
                           {"type", "piecewise_constant"},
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

}  // namespace blocksim::bench
