// One diagram, many runs: a CompiledDiagram is const and shared; each run has its own
// RunContext. Eight simulations of one diagram on eight threads at once give results
// bit-identical to the same simulations run one after the other.
#include <cstring>
#include <thread>

#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

// Every setting a run can differ in that does not change the diagram itself.
std::vector<SimulationSettings> eight_configurations(const SimulationSettings& base) {
  std::vector<SimulationSettings> out;
  auto with = [&](const std::string& method, double rtol, double dt, double t_final) {
    SimulationSettings s = base;
    s.solver.method = method;
    s.solver.rtol = rtol;
    if (dt > 0) s.solver.dt = dt;
    s.t_final = t_final;
    out.push_back(s);
  };
  with("bdf", 1e-6, 0, base.t_final);
  with("bdf", 1e-8, 0, base.t_final);
  with("adams", 1e-6, 0, base.t_final);
  with("bdf", 1e-4, 0, 0.5 * base.t_final);
  with("rk4", 1e-6, 1e-4, 0.2 * base.t_final);
  with("euler", 1e-6, 2e-5, 0.1 * base.t_final);
  with("adams", 1e-9, 0, 0.3 * base.t_final);
  with("bdf", 1e-7, 0, 0.7 * base.t_final);
  return out;
}

bool bit_identical(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

void expect_same(const SimulationResult& seq, const SimulationResult& par, std::size_t i) {
  EXPECT_TRUE(seq.complete) << i << ": " << seq.failure;
  EXPECT_EQ(seq.complete, par.complete) << i;
  EXPECT_EQ(seq.failure, par.failure) << i;
  EXPECT_TRUE(bit_identical(seq.times, par.times)) << "configuration " << i << ": times differ";
  EXPECT_TRUE(bit_identical(seq.values, par.values)) << "configuration " << i << ": signals differ";
  EXPECT_EQ(seq.stats.steps, par.stats.steps) << i;
  EXPECT_EQ(seq.rhs_evals, par.rhs_evals) << i;
  EXPECT_EQ(seq.state_events, par.state_events) << i;
  ASSERT_EQ(seq.events.size(), par.events.size());
  for (std::size_t k = 0; k < seq.events.size(); ++k) EXPECT_EQ(seq.events[k].count, par.events[k].count);
}

void run_concurrently(const std::string& diagram_file, double t_final) {
  nlohmann::json j = read_json(diagram_file);
  j["simulation"]["t_final"] = t_final;
  j.erase("plots");
  // Loaded as if from its own file: a URDF it names is relative to it.
  const LoadedDiagram loaded =
      load_diagram_text(j.dump(), registry(), source_path(diagram_file), source_tree_includes());
  const CompiledDiagram& diagram = *loaded.diagram;  // shared, const
  const auto configs = eight_configurations(loaded.spec.simulation);

  std::vector<SimulationResult> sequential;
  for (const auto& s : configs) sequential.push_back(simulate(diagram, s));

  std::vector<SimulationResult> parallel(configs.size());
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < configs.size(); ++i)
    threads.emplace_back([&, i] { parallel[i] = simulate(diagram, configs[i]); });
  for (auto& t : threads) t.join();

  for (std::size_t i = 0; i < configs.size(); ++i) expect_same(sequential[i], parallel[i], i);
  // The runs really differ from each other (the comparison is not trivially true).
  EXPECT_FALSE(bit_identical(sequential[0].values, sequential[1].values));
}

TEST(Concurrency, EightRunsOfFigure5AtOnceMatchTheSameRunsOneAfterTheOther) {
  run_concurrently("diagrams/fig5_nmpc_estimator49.json", 1.0);
}

TEST(Concurrency, EightRunsWithFrictionEventsAtOnceMatchTheSameRunsOneAfterTheOther) {
  // Stick-slip modes, saturation modes and zero crossings: all state in the run contexts.
  run_concurrently("diagrams/fig7_mismatch_estimator49.json", 2.0);
}

TEST(Concurrency, EightRunsOfTheUr5LoopAtOnceMatchTheSameRunsOneAfterTheOther) {
  // KDL's solvers and joints keep state (Joint caches its last pose): every run context
  // needs its own copies, or runs on other threads change this one's dynamics.
  run_concurrently("diagrams/arm6_nmpc_estimator49.json", 0.3);
}

TEST(Concurrency, OneRunContextReusedGivesTheSameRunAgain) {
  const LoadedDiagram loaded = load_text(read_json("diagrams/fig7_mismatch_estimator45.json").dump());
  SimulationSettings s = loaded.spec.simulation;
  s.t_final = 1.0;
  RunContext ctx(*loaded.diagram);
  const SimulationResult a = simulate(ctx, s);
  const SimulationResult b = simulate(ctx, s);  // reset() puts modes and counters back
  expect_same(a, b, 0);
  EXPECT_GT(a.state_events, 0) << "the check needs a run whose modes change";
}

TEST(Concurrency, ARequestedStopEndsARunInsideALongIntegrationStep) {
  // One output point at the end, a tiny fixed step: the stop is seen at the next
  // right-hand side, not at the end of the run.
  nlohmann::json j = read_json("diagrams/fig5_nmpc_estimator49.json");
  j.erase("plots");
  const LoadedDiagram loaded = load_text(j.dump());
  SimulationSettings s = loaded.spec.simulation;
  s.solver.method = "rk4";
  s.solver.dt = 1e-9;
  s.output_interval = s.t_final;
  StopSource stop;
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    stop.request_stop();
  });
  const SimulationResult r = simulate(*loaded.diagram, s, stop);
  stopper.join();
  EXPECT_FALSE(r.complete);
  EXPECT_THAT(r.failure, ::testing::HasSubstr("interrupted by a signal"));
  EXPECT_LT(r.t_reached, s.t_final);
  EXPECT_GE(r.rows(), 1u);
}

}  // namespace
}  // namespace blocksim::testing
