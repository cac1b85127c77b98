// Discrete blocks: sample hits, zero-order hold, unit delay, discrete integrator, each
// against a closed form (framework/solve/discrete_block.hpp has the semantics).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <string>

#include "blocks/standard_blocks.hpp"
#include "tests/test_support.hpp"
#include "tests/writer_support.hpp"
#include "cli_support.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/discrete_block.hpp"
#include "framework/solve/writer_thread.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {
namespace {

using nlohmann::json;

using testing::registry;  // every built-in block (tests/test_support.hpp)

LoadedDiagram load(const json& d) { return load_diagram_text(d.dump(), registry()); }

// The value of column `name` in the last row at or before t (rows after an event win).
double held(const SimulationResult& r, const std::string& name, double t) {
  const int c = r.column(name);
  EXPECT_GE(c, 0) << name;
  double v = NAN;
  for (std::size_t i = 0; i < r.rows(); ++i)
    if (r.times[i] <= t + 1e-12) v = r.values[i * r.columns.size() + static_cast<std::size_t>(c)];
  return v;
}

TEST(DiscreteTime, ZohSampledFirstOrderLoopIsExactAtTheSamples) {
  // x' = -a x + b u with u = -K x sampled and held every T: at the samples
  // x_(k+1) = (e^(-aT) - K b (1 - e^(-aT)) / a) x_k, whatever the integrator between them.
  const double a = 2.0, b = 3.0, K = 1.5, T = 0.05, x0 = 1.0;
  const json d = {{"name", "zoh_loop"},
                  {"blocks",
                   {{{"name", "plant"},
                     {"type", "state_space"},
                     {"params", {{"A", {{-a}}}, {"B", {{b}}}, {"C", {{1.0}}}, {"x0", x0}}}},
                    {{"name", "k"}, {"type", "gain"}, {"params", {{"k", -K}}}},
                    {{"name", "hold"}, {"type", "zero_order_hold"}, {"params", {{"sample_time", T}}}}}},
                  {"connections",
                   {{{"from", "plant.y"}, {"to", "k.u"}},
                    {{"from", "k.y"}, {"to", "hold.u"}},
                    {{"from", "hold.y"}, {"to", "plant.u"}}}},
                  {"log", {"plant.y", "hold.y"}},
                  {"simulation", {{"t_final", 1.0}, {"output_interval", T}, {"rtol", 1e-10}, {"atol", 1e-12}}}};
  LoadedDiagram ld = load(d);
  const SimulationResult r = simulate(*ld.diagram, ld.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  const double phi = std::exp(-a * T), gamma = b * (1 - phi) / a, m = phi - gamma * K;
  const int c = r.column("plant.y[0]");
  int checked = 0;
  for (std::size_t i = 0; i < r.rows(); ++i) {
    const double t = r.times[i];
    const long k = std::lround(t / T);
    if (std::abs(t - k * T) > 1e-12) continue;
    EXPECT_NEAR(r.values[i * r.columns.size() + c], x0 * std::pow(m, k), 1e-8) << "t = " << t;
    ++checked;
  }
  EXPECT_GE(checked, 20);
  // The hold between samples: u(t) = -K x(t_k) on [t_k, t_(k+1)).
  EXPECT_NEAR(held(r, "hold.y[0]", 0.5 * T), -K * x0, 1e-12);
  EXPECT_NEAR(held(r, "hold.y[0]", 10.5 * T), -K * x0 * std::pow(m, 10), 1e-8);
  // The hits are counted as sample hits, not time events, and make no event rows.
  EXPECT_EQ(r.sample_hits, 19);
  EXPECT_EQ(r.time_events, 0);
}

json chain(bool delays_first) {
  // A clock (u = t) sampled by a hold, then two unit delays: y = t_(k-2) on [t_k, t_(k+1)).
  json blocks = {{{"name", "one"}, {"type", "constant"}, {"params", {{"value", 1.0}}}},
                 {{"name", "clock"}, {"type", "integrator"}},
                 {{"name", "hold"}, {"type", "zero_order_hold"}, {"params", {{"sample_time", 0.1}}}}};
  json delays = {{{"name", "d1"}, {"type", "unit_delay"}, {"params", {{"sample_time", 0.1}, {"initial", -1.0}}}},
                 {{"name", "d2"}, {"type", "unit_delay"}, {"params", {{"sample_time", 0.1}, {"initial", -2.0}}}}};
  json all = json::array();
  if (delays_first) {
    for (auto& b : {delays[1], delays[0]}) all.push_back(b);
    for (auto& b : blocks) all.push_back(b);
  } else {
    for (auto& b : blocks) all.push_back(b);
    for (auto& b : delays) all.push_back(b);
  }
  return {{"name", "delays"},
          {"blocks", all},
          {"connections",
           {{{"from", "one.y"}, {"to", "clock.u"}},
            {{"from", "clock.y"}, {"to", "hold.u"}},
            {{"from", "hold.y"}, {"to", "d1.u"}},
            {{"from", "d1.y"}, {"to", "d2.u"}}}},
          {"log", {"hold.y", "d1.y", "d2.y"}},
          {"simulation", {{"t_final", 1.0}, {"output_interval", 0.05}}}};
}

TEST(DiscreteTime, AUnitDelayChainDelaysBySamplesWhateverTheBlockOrder) {
  for (bool delays_first : {false, true}) {
    LoadedDiagram ld = load(chain(delays_first));
    const SimulationResult r = simulate(*ld.diagram, ld.spec.simulation);
    ASSERT_TRUE(r.complete) << r.failure;
    for (int k = 0; k < 10; ++k) {
      const double t = 0.1 * k + 0.05;  // between hits k and k + 1
      EXPECT_NEAR(held(r, "hold.y[0]", t), 0.1 * k, 1e-9) << "k = " << k << (delays_first ? " (delays first)" : "");
      EXPECT_NEAR(held(r, "d1.y[0]", t), k >= 1 ? 0.1 * (k - 1) : -1.0, 1e-9) << "k = " << k;
      EXPECT_NEAR(held(r, "d2.y[0]", t), k >= 2 ? 0.1 * (k - 2) : k == 1 ? -1.0 : -2.0, 1e-9) << "k = " << k;
    }
  }
}

// A discrete block's states (and a sampled subsystem's inputs) change only at hits: the
// right-hand side writes their derivatives as zeros without asking the block, whatever the
// buffer held, and computes the others.
TEST(DiscreteTime, TheRightHandSideWritesZerosForHeldStates) {
  LoadedDiagram ld = load(chain(false));
  const CompiledDiagram& d = *ld.diagram;
  RunContext c(d);
  Eigen::VectorXd x(d.size()), xdot = Eigen::VectorXd::Constant(d.size(), std::nan(""));
  d.initial_state(x);
  ASSERT_EQ(c.rhs(0.05, x.data(), xdot.data()), 0) << c.last_fault();
  int held = 0;
  for (int b = 0; b < d.num_blocks(); ++b) {
    const bool discrete = dynamic_cast<const DiscreteBlock*>(&d.block(b)) != nullptr;
    held += discrete ? d.block(b).num_states() : 0;
    for (int i = 0; i < d.block(b).num_states(); ++i)
      if (discrete)
        EXPECT_EQ(xdot[d.state_offset(b) + i], 0.0) << b << " " << i;
      else
        EXPECT_TRUE(std::isfinite(xdot[d.state_offset(b) + i])) << b << " " << i;
  }
  EXPECT_GE(held, 3);
}

TEST(DiscreteTime, DiscreteIntegratorsOfARampMatchTheirSums) {
  // u = t sampled every T: trapezoidal sums it exactly (K t_k^2 / 2); forward Euler gives
  // K T^2 k (k - 1) / 2 and backward Euler K T^2 k (k + 1) / 2.
  const double T = 0.1, K = 2.0;
  json blocks = {{{"name", "one"}, {"type", "constant"}, {"params", {{"value", 1.0}}}},
                 {{"name", "clock"}, {"type", "integrator"}}};
  json conns = {{{"from", "one.y"}, {"to", "clock.u"}}};
  for (std::string m : {"forward_euler", "backward_euler", "trapezoidal"}) {
    blocks.push_back(
        {{"name", m}, {"type", "discrete_integrator"}, {"params", {{"sample_time", T}, {"k", K}, {"method", m}}}});
    conns.push_back({{"from", "clock.y"}, {"to", m + ".u"}});
  }
  const json d = {{"name", "ramp"},
                  {"blocks", blocks},
                  {"connections", conns},
                  {"log", {"forward_euler.y", "backward_euler.y", "trapezoidal.y"}},
                  {"simulation", {{"t_final", 1.0}, {"output_interval", 0.05}}}};
  LoadedDiagram ld = load(d);
  const SimulationResult r = simulate(*ld.diagram, ld.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  for (int k = 0; k < 10; ++k) {
    const double t = T * k + 0.05;
    EXPECT_NEAR(held(r, "trapezoidal.y[0]", t), K * (T * k) * (T * k) / 2, 1e-9) << "k = " << k;
    EXPECT_NEAR(held(r, "forward_euler.y[0]", t), K * T * T * k * (k - 1) / 2, 1e-9) << "k = " << k;
    EXPECT_NEAR(held(r, "backward_euler.y[0]", t), K * T * T * k * (k + 1) / 2, 1e-9) << "k = " << k;
  }
}

TEST(DiscreteTime, ALimitedIntegratorStopsAtItsLimitAndLeavesItAtOnce) {
  // u = +1 until t = 0.5, then -1 (a step); forward Euler, T = 0.1, upper = 0.25: the sum
  // climbs 0, 0.1, 0.2, 0.25, 0.25, 0.25 and, with no wind-up, falls from 0.25 at once.
  const json d = {
      {"name", "limited"},
      {"blocks",
       {{{"name", "u"},
         {"type", "piecewise_constant"},
         {"params", {{"times", {0.55}}, {"values", {{-1.0}}}, {"initial", 1.0}}}},
        {{"name", "i"}, {"type", "discrete_integrator"}, {"params", {{"sample_time", 0.1}, {"upper", 0.25}}}}}},
      {"connections", {{{"from", "u.y"}, {"to", "i.u"}}}},
      {"log", {"i.y"}},
      {"simulation", {{"t_final", 1.0}, {"output_interval", 0.05}}}};
  LoadedDiagram ld = load(d);
  const SimulationResult r = simulate(*ld.diagram, ld.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  const double expect[] = {0, 0.1, 0.2, 0.25, 0.25, 0.25, 0.25, 0.15, 0.05, -0.05};
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(held(r, "i.y[0]", 0.1 * k + 0.05), expect[k], 1e-12) << "k = " << k;
}

TEST(DiscreteTime, TheWriterThreadRecordsTheSameHeldValues) {
  LoadedDiagram ld = load(chain(false));
  const blocksim::testing::InlineAndThreaded r =
      blocksim::testing::run_inline_and_threaded(*ld.diagram, ld.spec.simulation);
  ASSERT_TRUE(r.threaded.complete) << r.threaded.failure;
  blocksim::testing::expect_same_rows(r);
}

TEST(DiscreteTime, HitTimesAreTheDecimalValues) {
  // 3 * 0.1 is 0.30000000000000004 in floating point; the hit (and its rows) is at 0.3.
  LoadedDiagram ld = load(chain(false));
  const std::vector<double> bps = ld.diagram->breakpoints(0.0, 1.0);
  ASSERT_EQ(bps.size(), 9u);
  EXPECT_EQ(bps[2], 0.3);
  EXPECT_EQ(bps[6], 0.7);
}

TEST(DiscreteTime, BadSampleTimesAreRefusedAtTheParameter) {
  struct Case {
    json st;
    std::string message;
  };
  for (const Case& c :
       {Case{0.0, "must be > 0"}, Case{-1.0, "must be > 0"}, Case{json::array({0.1, 0.1}), "offset 0.1"},
        Case{json::array({0.1, -0.01}), "offset -0.01"}, Case{json::array({0.1, 0.0, 1.0}), "Ts or [Ts, offset]"}}) {
    const json d = {{"name", "bad"},
                    {"blocks",
                     {{{"name", "one"}, {"type", "constant"}},
                      {{"name", "h"}, {"type", "zero_order_hold"}, {"params", {{"sample_time", c.st}}}}}},
                    {"connections", {{{"from", "one.y"}, {"to", "h.u"}}}},
                    {"simulation", {{"t_final", 1.0}}}};
    try {
      load(d);
      ADD_FAILURE() << c.st.dump() << " was accepted";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("/blocks/1/params/sample_time"), std::string::npos) << what;
      EXPECT_NE(what.find(c.message), std::string::npos) << what;
    }
  }
}

TEST(DiscreteTime, TooManyHitsAreRefusedAtLoadAndEndARunWithTheCount) {
  json d = {{"name", "fine"},
            {"blocks",
             {{{"name", "one"}, {"type", "constant"}},
              {{"name", "h"}, {"type", "zero_order_hold"}, {"params", {{"sample_time", 1e-9}}}}}},
            {"connections", {{{"from", "one.y"}, {"to", "h.u"}}}},
            {"simulation", {{"t_final", 100.0}}}};
  // Over the diagram's own span the loader (so `check` too) refuses it, at the parameter.
  testing::expect_input_error([&] { load(d); }, {"/blocks/1/params/sample_time", "1e+11 sample hits"});
  // A run whose span is made longer after loading meets the same limit at run time.
  d["blocks"][1]["params"]["sample_time"] = 1e-6;
  d["simulation"]["t_final"] = 1.0;
  LoadedDiagram ld = load(d);
  SimulationSettings s = ld.spec.simulation;
  s.t_final = 100.0;
  const SimulationResult r = simulate(*ld.diagram, s);
  EXPECT_FALSE(r.complete);
  EXPECT_NE(r.failure.find("sample hits"), std::string::npos) << r.failure;
  EXPECT_NE(r.failure.find("99999999 sample hits"), std::string::npos) << r.failure;
}

}  // namespace
}  // namespace blocksim

namespace blocksim {
namespace {

TEST(DiscreteTime, SampleHitsMakeNoEventRowsAndAGridRowOnAHitShowsTheValueAfterIt) {
  LoadedDiagram ld = load(chain(false));
  const SimulationResult r = simulate(*ld.diagram, ld.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  EXPECT_EQ(r.rows(), 21u);  // the 0.05 s grid over [0, 1], nothing else
  for (std::size_t i = 0; i < r.rows(); ++i) EXPECT_EQ(r.kinds[i], RowKind::sample) << "t = " << r.times[i];
  const int c = r.column("hold.y[0]");
  bool seen = false;
  for (std::size_t i = 0; i < r.rows(); ++i) {
    if (r.times[i] != 0.3) continue;
    seen = true;
    EXPECT_NEAR(r.values[i * r.columns.size() + static_cast<std::size_t>(c)], 0.3, 1e-12);
  }
  EXPECT_TRUE(seen) << "no row at t = 0.3";
  EXPECT_EQ(r.sample_hits, 9);
  EXPECT_EQ(r.time_events, 0);
}

}  // namespace
}  // namespace blocksim

namespace blocksim {
namespace {

TEST(DiscreteTime, AFixedStepDtMustDivideTheSampleTime) {
  json d = chain(false);
  d["simulation"]["solver"] = "rk4";
  d["simulation"]["dt"] = 0.03;
  try {
    load(d);
    ADD_FAILURE() << "dt = 0.03 against Ts = 0.1 was accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/simulation/dt"), std::string::npos) << what;
    EXPECT_NE(what.find("does not divide the sample time [0.1, 0] of block \"hold\""), std::string::npos) << what;
  }
  d["simulation"]["dt"] = 0.025;  // Ts / 4: steps land on every hit
  LoadedDiagram ld = load(d);
  const SimulationResult r = simulate(*ld.diagram, ld.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  EXPECT_NEAR(held(r, "d2.y[0]", 0.55), 0.3, 1e-12);  // the clock is linear: RK4 is exact
  SimulationSettings s = ld.spec.simulation;          // a setting changed after loading (the command line)
  s.solver.dt = 0.03;
  const SimulationResult bad = simulate(*ld.diagram, s);
  EXPECT_FALSE(bad.complete);
  EXPECT_NE(bad.failure.find("does not divide"), std::string::npos) << bad.failure;
}

}  // namespace
}  // namespace blocksim

namespace blocksim {
namespace {

TEST(DiscreteTime, CheckPrintsTheSampleTimeOfEveryBlock) {
  const auto dir = testing::temp_dir("discrete_check");
  json d = chain(false);
  for (int b : {2, 3, 4}) d["blocks"][b]["params"]["sample_time"] = {0.2, 0.05};  // hold, d1, d2
  std::filesystem::create_directories(dir);
  const auto file = dir / "chain.json";
  std::ofstream(file) << d.dump();
  const auto r = testing::cli({"check", file.string()});
  EXPECT_EQ(r.rc, 0) << r.err;
  for (const char* line : {"  clock: continuous\n", "  hold: discrete [0.2, 0.05]\n", "  d1: discrete [0.2, 0.05]\n",
                           "  d2: discrete [0.2, 0.05]\n"})
    EXPECT_NE(r.out.find(line), std::string::npos) << line << " not in:\n" << r.out;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace blocksim

namespace blocksim {
namespace {

TEST(DiscreteTime, Figure5WithTheTorqueHeldEveryTenthOfAMillisecondStillTracks) {
  // The shipped diagram: the plant sees the controller's torque through a zero-order hold
  // at the paper's Ts = 1e-4 s. It tracks as the continuous loop does (the hold's delay,
  // Ts / 2 on average, is far below the loop's time constants), and the torque the plant
  // gets is constant between hits.
  const std::string dir = std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/";
  LoadedDiagram held_d = load_diagram(dir + "fig5_zoh_torque_estimator49.json", registry());
  SimulationSettings s = held_d.spec.simulation;
  s.t_final = 3.95;
  s.output_interval = 5e-5;  // two rows per sample period
  const SimulationResult r = simulate(*held_d.diagram, s);
  ASSERT_TRUE(r.complete) << r.failure;
  // Hits k = 1 ... 39 499 in (0, 3.95); the one at 0.5 s is also the disturbance's switch,
  // a time event.
  EXPECT_EQ(r.sample_hits, 39498);
  EXPECT_EQ(r.time_events, 1);
  for (int j = 0; j < 2; ++j)
    EXPECT_LT(std::abs(held(r, "tracking_error.y[" + std::to_string(j) + "]", 3.9)), 1e-6) << "joint " << j + 1;
  const int hold = r.column("hold.y[0]"), law = r.column("controller/saturation.y[0]");
  int compared = 0;
  for (std::size_t i = 0; i + 1 < r.rows(); ++i) {
    const double t = r.times[i];
    const long k = std::lround(t / 1e-4);
    if (std::abs(t - k * 1e-4) > 1e-12 || r.kinds[i] != RowKind::sample || t < 1.0) continue;
    const std::size_t w = r.columns.size();
    // At the hit the hold takes the law's torque; half a period later it still has it.
    EXPECT_EQ(r.values[i * w + hold], r.values[i * w + law]) << "t = " << t;
    if (r.times[i + 1] - t < 0.6e-4) {
      EXPECT_EQ(r.values[(i + 1) * w + hold], r.values[i * w + hold]) << "t = " << t;
    }
    ++compared;
  }
  EXPECT_GT(compared, 20000);
}

}  // namespace
}  // namespace blocksim

#include <unsupported/Eigen/MatrixFunctions>

namespace blocksim {
namespace {

TEST(DiscreteTime, TheZohDiscretizationOfALinearSystemIsExactAtTheSamples) {
  // x' = A x + B u with u held (a sampled sine): Phi = e^(A T), Gamma = int_0^T e^(A s) ds B
  // (from the exponential of [[A, B], [0, 0]] T) make a discrete_state_space that equals
  // the continuous state_space at every sample, whatever u does.
  const double T = 0.05;
  Eigen::Matrix2d A;
  A << 0.0, 1.0, -4.0, -0.4;
  const Eigen::Vector2d B(0.0, 1.0);
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  M.topLeftCorner<2, 2>() = A * T;
  M.topRightCorner<2, 1>() = B * T;
  const Eigen::Matrix3d E = M.exp();
  const json Phi = {{E(0, 0), E(0, 1)}, {E(1, 0), E(1, 1)}}, Gamma = {{E(0, 2)}, {E(1, 2)}};
  const json d = {
      {"name", "c2d"},
      {"blocks",
       {{{"name", "u"}, {"type", "sine"}, {"params", {{"omega", 3.0}, {"amplitude", 2.0}}}},
        {{"name", "hold"}, {"type", "zero_order_hold"}, {"params", {{"sample_time", T}}}},
        {{"name", "plant"},
         {"type", "state_space"},
         {"params",
          {{"A", {{0.0, 1.0}, {-4.0, -0.4}}}, {"B", {{0.0}, {1.0}}}, {"C", {{1.0, 0.0}}}, {"x0", {0.3, -0.2}}}}},
        {{"name", "model"},
         {"type", "discrete_state_space"},
         {"params", {{"A", Phi}, {"B", Gamma}, {"C", {{1.0, 0.0}}}, {"x0", {0.3, -0.2}}, {"sample_time", T}}}}}},
      {"connections",
       {{{"from", "u.y"}, {"to", "hold.u"}},
        {{"from", "hold.y"}, {"to", "plant.u"}},
        {{"from", "u.y"}, {"to", "model.u"}}}},
      {"log", {"plant.y", "model.y"}},
      {"simulation", {{"t_final", 2.0}, {"output_interval", T}, {"rtol", 1e-10}, {"atol", 1e-12}}}};
  LoadedDiagram ld = load(d);
  const SimulationResult r = simulate(*ld.diagram, ld.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  const std::size_t w = r.columns.size();
  const int p = r.column("plant.y[0]"), m = r.column("model.y[0]");
  double worst = 0, scale = 0;
  for (std::size_t i = 0; i < r.rows(); ++i) {
    worst = std::max(worst, std::abs(r.values[i * w + p] - r.values[i * w + m]));
    scale = std::max(scale, std::abs(r.values[i * w + p]));
  }
  EXPECT_GT(scale, 0.2);
  EXPECT_LT(worst, 1e-8) << "the discrete model leaves the continuous plant at the samples";
  EXPECT_EQ(r.rows(), 41u);  // one row per sample, nothing else
}

}  // namespace
}  // namespace blocksim

namespace blocksim {
namespace {

TEST(DiscreteTime, TwoRatesMeetOnlyThroughAHold) {
  json d = chain(false);
  d["blocks"][4]["params"]["sample_time"] = 0.2;  // d2 reads d1 (0.1 s) at 0.2 s
  try {
    load(d);
    ADD_FAILURE() << "a unit delay reading another rate directly was accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/connections/3/to"), std::string::npos) << what;
    EXPECT_NE(what.find("d2.u (discrete [0.2, 0]) reads d1.y (discrete [0.1, 0]) at another rate"), std::string::npos)
        << what;
  }
  // With a hold at d2's rate between them it loads, and d2 delays the 0.2 s samples.
  d["blocks"].push_back({{"name", "rt"}, {"type", "zero_order_hold"}, {"params", {{"sample_time", 0.2}}}});
  d["connections"][3] = {{"from", "d1.y"}, {"to", "rt.u"}};
  d["connections"].push_back({{"from", "rt.y"}, {"to", "d2.u"}});
  d["log"].push_back("rt.y");
  LoadedDiagram ld = load(d);
  const SimulationResult r = simulate(*ld.diagram, ld.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  // rt holds d1 = t_(k-1) sampled at 0.2 s hits (0.1 at t = 0.2, 0.3 at 0.4); d2 is one 0.2 s hit later.
  EXPECT_NEAR(held(r, "rt.y[0]", 0.45), 0.3, 1e-9);
  EXPECT_NEAR(held(r, "d2.y[0]", 0.45), 0.1, 1e-9);
}

// A gain between two discrete blocks takes its driver's rate (inherited): the rate check
// sees through it, and `blocksim check` prints it, with constants and mixed rates.
TEST(DiscreteTime, InheritedRatesAreSeenThroughAndPrinted) {
  auto diagram = [](double delay_ts) {
    return json{{"name", "inherit"},
                {"blocks",
                 {{{"name", "clock"}, {"type", "integrator"}},
                  {{"name", "one"}, {"type", "constant"}, {"params", {{"value", 1.0}}}},
                  {{"name", "hold"}, {"type", "zero_order_hold"}, {"params", {{"sample_time", 0.1}}}},
                  {{"name", "slow"}, {"type", "zero_order_hold"}, {"params", {{"sample_time", 0.3}}}},
                  {{"name", "g"}, {"type", "gain"}, {"params", {{"k", 2.0}}}},
                  {{"name", "s"}, {"type", "sum"}, {"params", {{"signs", "++"}}}},
                  {{"name", "mixed"}, {"type", "sum"}, {"params", {{"signs", "++"}}}},
                  {{"name", "two"}, {"type", "gain"}, {"params", {{"k", 2.0}}}},
                  {{"name", "d"}, {"type", "unit_delay"}, {"params", {{"sample_time", delay_ts}}}}}},
                {"connections",
                 {{{"from", "one.y"}, {"to", {"clock.u", "two.u", "s.u2"}}},
                  {{"from", "clock.y"}, {"to", {"hold.u", "slow.u"}}},
                  {{"from", "hold.y"}, {"to", {"g.u", "mixed.u1"}}},
                  {{"from", "g.y"}, {"to", "s.u1"}},
                  {{"from", "slow.y"}, {"to", "mixed.u2"}},
                  {{"from", "s.y"}, {"to", "d.u"}}}},
                {"simulation", {{"t_final", 1.0}}}};
  };
  try {
    load(diagram(0.2));
    ADD_FAILURE() << "a unit delay reading another rate through a gain and a sum was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("d.u (discrete [0.2, 0]) reads s.y (inherited [0.1, 0]) at another rate"),
              std::string::npos)
        << e.what();
  }
  const auto dir = testing::temp_dir("inherit_check");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "d.json") << diagram(0.1).dump();
  const auto r = testing::cli({"check", (dir / "d.json").string()});
  EXPECT_EQ(r.rc, 0) << r.err;
  for (const char* line :
       {"  clock: continuous\n", "  one: constant\n", "  two: constant\n", "  hold: discrete [0.1, 0]\n",
        "  g: inherited [0.1, 0]\n", "  s: inherited [0.1, 0]\n", "  mixed: continuous\n", "  d: discrete [0.1, 0]\n"})
    EXPECT_NE(r.out.find(line), std::string::npos) << line << " not in:\n" << r.out;
  std::filesystem::remove_all(dir);
}

// A hit that changes nothing continuous (a hold of a constant) does not restart the
// integrator; one whose held value changes does.
TEST(DiscreteTime, AHitThatChangesNothingDoesNotRestartTheIntegrator) {
  auto run = [](const json& source, const std::string& method) {
    const json d = {{"name", "quiet"},
                    {"blocks",
                     {source,
                      {{"name", "hold"}, {"type", "zero_order_hold"}, {"params", {{"sample_time", 0.01}}}},
                      {{"name", "i"}, {"type", "integrator"}}}},
                    {"connections", {{{"from", "src.y"}, {"to", "hold.u"}}, {{"from", "hold.y"}, {"to", "i.u"}}}},
                    {"log", {"i.y"}},
                    {"simulation", {{"t_final", 1.0}, {"solver", method}, {"dt", 0.01}}}};
    LoadedDiagram ld = load(d);
    SimulationResult r = simulate(*ld.diagram, ld.spec.simulation);
    EXPECT_TRUE(r.complete) << r.failure;
    return r;
  };
  const json constant = {{"name", "src"}, {"type", "constant"}, {"params", {{"value", 3.0}}}};
  const json sine = {{"name", "src"}, {"type", "sine"}, {"params", {{"omega", 2.0}}}};
  for (const std::string m : {"bdf", "rk4"}) {
    const SimulationResult quiet = run(constant, m), busy = run(sine, m);
    EXPECT_EQ(quiet.sample_hits, 99) << m;
    EXPECT_EQ(quiet.stats.restarts, 0) << m;  // the hold took 3 at t = 0; no later hit changes it
    EXPECT_EQ(busy.stats.restarts, 99) << m;
    EXPECT_NEAR(quiet.values.back(), 3.0, 1e-8) << m;  // 3 t at t = 1: the hit at t = 0 took the value
  }
}

}  // namespace
}  // namespace blocksim
