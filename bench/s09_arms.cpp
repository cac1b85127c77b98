// Section 9: arms from URDF: the figure-5 loop on n = 2, 6 (UR5), 7 (Panda) and a generated
// 20-link chain: one right-hand side and a whole run against n.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <fstream>

#include "bench/bench_support.hpp"

namespace blocksim::bench {

// A serial chain of n links for section 9: joints alternating about z and y (so gravity
// loads every other one), 0.15 m links, masses falling from 3 kg towards the tip.
std::string chain_urdf(int n) {
  std::ostringstream o;
  o << "<robot name=\"chain" << n << "\"><link name=\"base\"/>";
  for (int i = 1; i <= n; ++i) {
    const double m = 3.0 * std::pow(0.9, i - 1), l = 0.15;
    o << "<joint name=\"j" << i << "\" type=\"revolute\"><parent link=\""
      << (i == 1 ? std::string("base") : "l" + std::to_string(i - 1)) << "\"/><child link=\"l" << i
      << "\"/><origin xyz=\"" << (i == 1 ? 0.0 : l) << " 0 0\"/><axis xyz=\"" << (i % 2 ? "0 0 1" : "0 1 0")
      << "\"/><limit lower=\"-3\" upper=\"3\" effort=\"1000\" velocity=\"10\"/></joint>"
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
  std::printf(
      "| arm | states | one RHS [us] | RHS / two-link's | steps | RHS evals | Jacobians | 5 s run [ms] | run / "
      "two-link's |\n"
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
    std::printf("| %s | %d | %.2f | %.1fx | %ld | %ld | %ld | %.1f | %.1fx |\n", c.label.c_str(), g.size(),
                1e6 * best_rhs, best_rhs / rhs0, r.stats.steps, r.rhs_evals, r.stats.jac_evals, 1e3 * best,
                best / run0);
    if (!r.complete) std::printf("(run failed: %s)\n", r.failure.c_str());
  }
  std::printf(
      "\n(The two-link runs log at 1e-2 s like the others; target: the 6-DoF loop's 5 s run at most 10x "
      "the two-link loop's, same solver settings.)\n\n");
  std::error_code ec;
  std::filesystem::remove(chain, ec);
}

}  // namespace blocksim::bench
