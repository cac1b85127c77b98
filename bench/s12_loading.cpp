// Section 12: loading grows as its input does. A diagram with n and with 2n of something
// (an ode block's constants, entries of its log list, instances of a subsystem file) is
// loaded and checked, as `blocksim check` does, and its results' columns laid out; the ratio of the two times is about
// 2 for work linear in n and 4 for quadratic work. Each file is written once and loaded three times (the median).
#include <cstdio>
#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "bench/bench_support.hpp"

namespace blocksim::bench {

namespace {

using json = nlohmann::json;

json ode_with_constants(int n) {
  json c = json::object();
  for (int i = 0; i < n; ++i) c["c" + std::to_string(i)] = 1.0;
  return {{"blocksim", 1},
          {"name", "constants"},
          {"blocks",
           {{{"name", "o"},
             {"type", "ode"},
             {"params", {{"states", {{"x", 1.0}}}, {"derivatives", {"-c0*x"}}, {"constants", c}}}}}}};
}

json constants_logged(int n) {
  json d = {{"blocksim", 1}, {"name", "logs"}, {"blocks", json::array()}, {"log", json::array()}};
  for (int i = 0; i < n; ++i) {
    d["blocks"].push_back({{"name", "c" + std::to_string(i)}, {"type", "constant"}, {"params", {{"value", 1.0}}}});
    d["log"].push_back("c" + std::to_string(i) + ".y");
  }
  return d;
}

// n instances of a 100-block subsystem file (written beside the diagram).
json instances(int n, const std::filesystem::path& dir) {
  json mid = {{"name", "mid"}, {"interface", {{"outputs", {{"y", "c0.y"}}}}}, {"blocks", json::array()}};
  for (int i = 0; i < 100; ++i)
    mid["blocks"].push_back({{"name", "c" + std::to_string(i)}, {"type", "constant"}, {"params", {{"value", 1.0}}}});
  std::ofstream(dir / "mid.json") << mid.dump();
  json d = {{"blocksim", 1}, {"name", "wide"}, {"blocks", json::array()}};
  for (int i = 0; i < n; ++i) d["blocks"].push_back({{"name", "s" + std::to_string(i)}, {"subsystem", "mid.json"}});
  return d;
}

// Loading and the results' column layout a run starts with (LogLayout::of: once
// quadratic in the logged signals).
double load_time(const BlockRegistry& reg, const std::filesystem::path& file) {
  return median_time(3, [&] {
    const LoadedDiagram d = load_diagram(file.string(), reg);
    (void)LogLayout::of(*d.diagram);
  });
}

}  // namespace

void loading_scales(const BlockRegistry& reg, bool quick) {
  std::printf("== 12. Loading against the size of its input: t(2n) / t(n) (2: linear, 4: quadratic) ==\n");
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "blocksim_bench_loading";
  std::filesystem::create_directories(dir);
  const int k = quick ? 4 : 1;
  struct Case {
    const char* what;
    int n;
    std::function<json(int)> make;
  };
  const std::vector<Case> cases = {
      {"ode constants", 100000 / k, ode_with_constants},
      {"log entries (and blocks)", 40000 / k, constants_logged},
      {"subsystem instances x 100 blocks", 2000 / k, [&](int n) { return instances(n, dir); }},
  };
  std::printf("%-34s %8s %10s %10s %8s\n", "input", "n", "t(n) s", "t(2n) s", "ratio");
  for (const auto& c : cases) {
    double t[2];
    for (int m = 0; m < 2; ++m) {
      const std::filesystem::path f = dir / ("d" + std::to_string(m) + ".json");
      std::ofstream(f) << c.make(c.n * (m + 1)).dump();
      t[m] = load_time(reg, f);
    }
    std::printf("%-34s %8d %10.3f %10.3f %8.2f\n", c.what, c.n, t[0], t[1], t[1] / t[0]);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace blocksim::bench
