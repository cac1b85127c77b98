// Section 2: scaling with diagram size, a chain of N gain blocks (N = 10 ... 10 000).
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_support.hpp"

#include "framework/solve/run_context.hpp"

namespace blocksim::bench {

std::string chain_diagram(int n) {
  std::string s = R"({"name": "chain", "blocks": [{"name": "src", "type": "sine"},)";
  for (int i = 0; i < n; ++i)
    s += R"({"name": "g)" + std::to_string(i) + R"(", "type": "gain", "params": {"k": 0.999}},)";
  s += R"({"name": "x", "type": "integrator"}], "connections": [)";
  s += R"({"from": "src.y", "to": "g0.u"},)";
  for (int i = 1; i < n; ++i)
    s += R"({"from": "g)" + std::to_string(i - 1) + R"(.y", "to": "g)" + std::to_string(i) + R"(.u"},)";
  s += R"({"from": "g)" + std::to_string(n - 1) + R"(.y", "to": "x.u"}], "log": ["x.y"]})";
  return s;
}

void chain_scaling(const BlockRegistry& reg, bool quick) {
  std::printf("## 2. Scaling with diagram size: a chain of N gain blocks\n\n");
  std::printf(
      "| N | load + validate + schedule [ms] | per block [us] | one RHS [us] | per block [ns] "
      "|\n|---|---|---|---|---|\n");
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
    std::printf("| %d | %.3f | %.2f | %.3f | %.1f |\n", n, 1e3 * tl, 1e6 * tl / n, 1e6 * tr / reps,
                1e9 * tr / reps / n);
  }
  std::printf("\n");
}

}  // namespace blocksim::bench
