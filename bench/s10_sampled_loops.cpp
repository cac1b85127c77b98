// Section 10: discrete time: figure 5 with the torque held every Ts.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"

namespace blocksim::bench {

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

}  // namespace blocksim::bench
