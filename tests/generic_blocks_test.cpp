// The generic blocks, each against its defining formula.
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

TEST(GenericBlocks, GainScalarAndMatrix) {
  auto s = registry().create("gain", {{"k", 2.5}, {"size", 3}});
  BlockHarness hs(*s);
  hs.set_input("u", Eigen::Vector3d(1, -2, 4));
  EXPECT_EQ(hs.output("y"), Eigen::VectorXd(Eigen::Vector3d(2.5, -5, 10)));
  auto m = registry().create("gain", {{"k", {{1, 2}, {3, 4}, {5, 6}}}});
  BlockHarness hm(*m);
  hm.set_input("u", Eigen::Vector2d(1, -1));
  EXPECT_EQ(hm.output("y"), Eigen::VectorXd(Eigen::Vector3d(-1, -1, -1)));
}

TEST(GenericBlocks, SumWithSigns) {
  auto b = registry().create("sum", {{"signs", "+-+"}, {"size", 2}});
  BlockHarness h(*b);
  h.set_input("u1", Eigen::Vector2d(1, 2));
  h.set_input("u2", Eigen::Vector2d(10, 20));
  h.set_input("u3", Eigen::Vector2d(100, 200));
  EXPECT_EQ(h.output("y"), Eigen::VectorXd(Eigen::Vector2d(91, 182)));
  expect_input_error([] { registry().create("sum", {{"signs", "+*"}}); }, {"signs", "*"});
}

TEST(GenericBlocks, MuxAndDemuxAreInverse) {
  auto mux = registry().create("mux", {{"sizes", {2, 1}}});
  auto demux = registry().create("demux", {{"sizes", {2, 1}}});
  BlockHarness m(*mux), d(*demux);
  m.set_input("u1", Eigen::Vector2d(1, 2));
  m.set_input("u2", Eigen::VectorXd::Constant(1, 3));
  const Eigen::VectorXd y = m.output("y");
  EXPECT_EQ(y, Eigen::VectorXd(Eigen::Vector3d(1, 2, 3)));
  d.set_input("u", y);
  EXPECT_EQ(d.output("y1"), Eigen::VectorXd(Eigen::Vector2d(1, 2)));
  EXPECT_EQ(d.output("y2"), Eigen::VectorXd::Constant(1, 3));
}

TEST(GenericBlocks, ASaturatedSignalNeverLeavesItsBoundsOnAnyRow) {
  // Figure 5's torques (limits +-500 N m) cross the limits 28 times; the rows at a located
  // crossing, where the mode is still "between the limits" while u is a root-finding
  // tolerance beyond one, must still be within them.
  const SimulationResult r = run_json(read_json("diagrams/fig5_nmpc_estimator49.json"));
  ASSERT_TRUE(r.complete) << r.failure;
  ASSERT_GE(r.state_events, 20);
  int event_rows = 0;
  for (const char* c : {"controller/saturation.y[0]", "controller/saturation.y[1]"}) {
    const int col = r.column(c);
    ASSERT_GE(col, 0) << c;
    for (std::size_t i = 0; i < r.rows(); ++i) {
      const double y = r.at(i, static_cast<std::size_t>(col));
      ASSERT_LE(std::abs(y), 500.0) << c << " at t = " << r.times[i] << " (row kind " << static_cast<int>(r.kinds[i])
                                    << ")";
      event_rows += r.kinds[i] != RowKind::sample && std::abs(y) == 500.0;
    }
  }
  EXPECT_GT(event_rows, 0);  // the rows at the crossings were checked
}

TEST(GenericBlocks, SaturationClipsElementWise) {
  for (bool events : {false, true}) {
    auto b = registry().create("saturation", {{"lower", {-1, 0}}, {"upper", {1, 5}}, {"zero_crossings", events}});
    BlockHarness h(*b);
    h.set_input("u", Eigen::Vector2d(-3, 2));
    h.settle_modes();
    EXPECT_EQ(h.output("y"), Eigen::VectorXd(Eigen::Vector2d(-1, 2)));
    h.set_input("u", Eigen::Vector2d(0.5, 7));
    h.settle_modes();
    EXPECT_EQ(h.output("y"), Eigen::VectorXd(Eigen::Vector2d(0.5, 5)));
    if (events) {
      EXPECT_EQ(h.modes(), Eigen::VectorXi(Eigen::Vector4i(0, 1, 0, 0).head(2)));
    }
  }
  expect_input_error(
      [] {
        registry().create("saturation", {{"lower", 2}, {"upper", 1}});
      },
      {"upper", "is below lower"});
}

TEST(GenericBlocks, SineAndStepAndPiecewiseConstant) {
  auto s = registry().create("sine", {{"amplitude", 2.0}, {"omega", 3.0}, {"phase", 0.5}, {"bias", 1.0}});
  BlockHarness hs(*s);
  EXPECT_DOUBLE_EQ(hs.output("y", 0.7)[0], 2 * std::sin(3 * 0.7 + 0.5) + 1);
  auto st = registry().create("step", {{"time", 2.0}, {"before", 1.0}, {"after", -1.0}});
  BlockHarness ht(*st);
  EXPECT_EQ(ht.output("y", 1.999)[0], 1.0);
  EXPECT_EQ(ht.output("y", 2.0)[0], -1.0);
  auto pc =
      registry().create("piecewise_constant", {{"times", {0.5, 4.0}}, {"values", {{10, 10}, {0, 0}}}, {"initial", 0}});
  BlockHarness hp(*pc);
  EXPECT_EQ(hp.output("y", 0.49)[0], 0.0);
  EXPECT_EQ(hp.output("y", 0.5)[1], 10.0);
  EXPECT_EQ(hp.output("y", 3.99)[0], 10.0);
  EXPECT_EQ(hp.output("y", 4.0)[0], 0.0);
  expect_input_error(
      [] {
        registry().create("piecewise_constant", {{"times", {1.0, 0.5}}, {"values", {{1}, {2}}}});
      },
      {"times", "must increase strictly"});
}

TEST(GenericBlocks, PiecewiseConstantWithManySwitchesMatchesALinearScan) {
  // 2001 switching times with irregular gaps; at each time, just before and between, the
  // value is the row of the last time <= t (found here by a plain scan).
  std::vector<double> times;
  nlohmann::json values = nlohmann::json::array();
  double t = 0.1;
  for (int i = 0; i <= 2000; ++i) {
    times.push_back(t);
    values.push_back({static_cast<double>(i), -static_cast<double>(i)});
    t += 0.001 * (1 + (i * 7919) % 13);
  }
  auto pc = registry().create("piecewise_constant", {{"times", times}, {"values", values}, {"initial", -1.0}});
  BlockHarness h(*pc);
  auto expected = [&](double at) {
    double v = -1.0;
    for (std::size_t i = 0; i < times.size(); ++i)
      if (times[i] <= at) v = static_cast<double>(i);
    return v;
  };
  for (std::size_t i = 0; i < times.size(); i += 37) {
    for (double at : {times[i], std::nextafter(times[i], 0.0), times[i] + 1e-4}) {
      ASSERT_EQ(h.output("y", at)[0], expected(at)) << "t = " << at;
      ASSERT_EQ(h.output("y", at)[1], at < times[0] ? -1.0 : -expected(at));
    }
  }
  EXPECT_EQ(h.output("y", 0.0)[0], -1.0);
  EXPECT_EQ(h.output("y", 1e9)[0], 2000.0);
}

TEST(GenericBlocks, DisturbanceSwitchesExactlyAtItsBreakpoints) {
  auto r = run_json(read_json("diagrams/fig2_nmpc_no_compensation.json"));
  ASSERT_TRUE(r.complete);
  const int c = r.column("disturbance.y[0]");
  int rows_at_05 = 0, rows_at_4 = 0;
  for (std::size_t i = 0; i < r.rows(); ++i) {
    const double t = r.times[i], v = r.at(i, static_cast<std::size_t>(c));
    if (t == 0.5) {
      EXPECT_EQ(v, rows_at_05++ == 0 ? 0.0 : 10.0);
    }
    if (t == 4.0) {
      EXPECT_EQ(v, rows_at_4++ == 0 ? 10.0 : 0.0);
    }
    if (t > 0.5 && t < 4.0) {
      EXPECT_EQ(v, 10.0);
    }
  }
  EXPECT_EQ(rows_at_05, 2);
  EXPECT_EQ(rows_at_4, 2);
  EXPECT_EQ(r.time_events, 2);
  // Every event, in time (2) or in state (the saturation's limits), restarts the solver.
  EXPECT_EQ(r.stats.restarts, r.time_events + r.state_events);
}

}  // namespace
}  // namespace blocksim::testing
