// Section 6: equations in the diagram: the figure-5 plant as an `ode` block (muParser
// bytecode) against the C++ two_link_arm block, per evaluation and per run.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"

#include <fstream>

#include <nlohmann/json.hpp>

namespace blocksim::bench {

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
  std::printf(
      "per evaluation (derivatives + the outputs y, qd, x): ode %.0f ns, two_link_arm %.0f ns: ratio %.2f "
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

}  // namespace blocksim::bench
