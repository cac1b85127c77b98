// State events against analytic sequences: a bouncing ball (state reset), a sine through a
// saturation (entry/exit times), a mass with Coulomb + viscous friction (stick, slide,
// stick-slip), and the mismatched figure-7 loops.
#include "blocks/standard_blocks.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

// A ball under gravity: h' = v, v' = -g; at impact (h falls through 0) v -> -e v.
class BouncingBall final : public Block {
 public:
  explicit BouncingBall(const Params& p) : g_(p.number("g")), e_(p.number("e")) {
    declare_output("h", 1, Feedthrough::none());
    declare_output("v", 1, Feedthrough::none());
    declare_state(Eigen::Vector2d(p.number("h0"), 0.0));
    declare_modes(Eigen::VectorXi::Zero(1));  // no real mode: update_modes does the reset
    declare_zero_crossings({"impact"});
  }
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override {
    y[0] = ctx.state()[port];
  }
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xd) const override {
    xd[0] = ctx.state()[1];
    xd[1] = -g_;
  }
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override { g[0] = ctx.state()[0]; }
  bool update_modes(const Context&, const int* crossed, Eigen::Ref<Eigen::VectorXi>,
                    Eigen::Ref<Eigen::VectorXd> x) const override {
    if (crossed[0] >= 0 || x[1] >= 0) return false;
    x[0] = 0.0;
    x[1] = -e_ * x[1];
    return true;
  }
  static BlockType type() {
    return make_block_type<BouncingBall>(
        "bouncing_ball", "test ball",
        {ParamSpec::number("g", 9.81, ""), ParamSpec::number("e", 0.8, ""), ParamSpec::number("h0", 1.0, "")});
  }

 private:
  double g_, e_;
};

const BlockRegistry& event_registry() {
  static const BlockRegistry r = [] {
    BlockRegistry reg;
    register_standard_blocks(reg);
    reg.add(BouncingBall::type());
    return reg;
  }();
  return r;
}

SimulationResult run_with(const nlohmann::json& d) {
  LoadedDiagram l = load_diagram_text(d.dump(), event_registry());
  return simulate(*l.diagram, l.spec.simulation);
}

// Times at which two consecutive rows share t (events and breakpoints).
std::vector<double> event_rows(const SimulationResult& r) {
  std::vector<double> out;
  for (std::size_t i = 1; i < r.rows(); ++i)
    if (r.times[i] == r.times[i - 1]) out.push_back(r.times[i]);
  return out;
}

nlohmann::json ball(double t_final, const std::string& solver = "bdf") {
  return {{"name", "ball"},
          {"blocks", {{{"name", "ball"}, {"type", "bouncing_ball"}, {"params", {{"e", 0.8}, {"h0", 1.0}}}}}},
          {"simulation",
           {{"t_final", t_final},
            {"solver", solver},
            {"rtol", 1e-10},
            {"atol", 1e-12},
            {"dt", 1e-3},
            {"output_interval", 1e-3}}}};
}

TEST(Events, BouncingBallImpactsAndApexesFollowTheAnalyticSequence) {
  for (const char* solver : {"bdf", "rk4"}) {
    auto r = run_with(ball(3.0, solver));
    ASSERT_TRUE(r.complete) << solver << ": " << r.failure;
    const double g = 9.81, e = 0.8, t1 = std::sqrt(2.0 / g), v1 = g * t1;
    const std::vector<double> impacts = event_rows(r);
    ASSERT_GE(impacts.size(), 5u) << solver;
    double t = t1, v = v1;
    for (std::size_t k = 0; k < impacts.size(); ++k) {
      EXPECT_NEAR(impacts[k], t, 1e-8) << solver << " impact " << k;
      v *= e;  // speed after the impact
      t += 2 * v / g;
    }
    // Apex after the k-th impact: (e^k v1)^2 / (2 g) = e^(2k) h0; the grid holds it to
    // within g dt^2 / 8.
    for (std::size_t k = 0; k + 1 < impacts.size(); ++k) {
      double apex = 0;
      for (std::size_t i = 0; i < r.rows(); ++i)
        if (r.times[i] > impacts[k] && r.times[i] < impacts[k + 1]) apex = std::max(apex, r.at(i, 0));
      EXPECT_NEAR(apex, std::pow(e, 2.0 * (k + 1)), 2e-6) << solver << " apex " << k;
    }
  }
}

TEST(Events, BouncingBallPastTheAccumulationPointStopsAsZeno) {
  // The impacts accumulate at t = t1 (1 + 2 e / (1 - e)) = 4.06 s.
  auto r = run_with(ball(5.0));
  ASSERT_FALSE(r.complete);
  EXPECT_THAT(r.failure, ::testing::HasSubstr("Zeno"));
  EXPECT_THAT(r.failure, ::testing::HasSubstr("block \"ball\""));
  EXPECT_GT(r.t_reached, 4.0);
  EXPECT_LT(r.t_reached, 4.07);
}

nlohmann::json sine_saturation(const std::string& solver) {
  return {{"name", "sinesat"},
          {"blocks",
           {{{"name", "s"}, {"type", "sine"}},
            {{"name", "sat"}, {"type", "saturation"}, {"params", {{"lower", -0.5}, {"upper", 0.5}}}},
            {{"name", "int"}, {"type", "integrator"}}}},
          {"connections", {{{"from", "s.y"}, {"to", "sat.u"}}, {{"from", "sat.y"}, {"to", "int.u"}}}},
          {"simulation",
           {{"t_final", 6.2},
            {"solver", solver},
            {"rtol", 1e-10},
            {"atol", 1e-12},
            {"dt", 1e-3},
            {"output_interval", 0.01}}},
          {"log", {"s.y", "sat.y", "int.y"}}};
}

TEST(Events, SineThroughSaturationEntersAndLeavesAtTheAnalyticTimes) {
  const double pi = std::acos(-1.0);
  const std::vector<double> expected = {pi / 6, 5 * pi / 6, 7 * pi / 6, 11 * pi / 6};
  for (const char* solver : {"bdf", "adams", "dirk", "erk", "rk4", "euler"}) {
    auto r = run_with(sine_saturation(solver));
    ASSERT_TRUE(r.complete) << solver << ": " << r.failure;
    const auto ev = event_rows(r);
    ASSERT_EQ(ev.size(), expected.size()) << solver;
    for (std::size_t k = 0; k < ev.size(); ++k) EXPECT_NEAR(ev[k], expected[k], 1e-9) << solver;
    // The output is exact: the limit while saturated, the input elsewhere.
    for (std::size_t i = 0; i < r.rows(); ++i) {
      const double u = r.at(i, 0), y = r.at(i, 1);
      if (std::abs(u) > 0.5 + 1e-9) {
        EXPECT_EQ(std::abs(y), 0.5) << solver << " t=" << r.times[i];
      }
      if (std::abs(u) < 0.5 - 1e-9) {
        EXPECT_EQ(y, u) << solver << " t=" << r.times[i];
      }
    }
    if (std::string(solver) == "euler") continue;  // first order: the integral is less exact
    // Its integral at pi: 2 (1 - cos(pi/6)) + 0.5 (2 pi / 3).
    const double at_pi = 2 * (1 - std::cos(pi / 6)) + pi / 3;
    const double t_row = 3.14;  // last grid row before pi; add the remaining sliver exactly
    const double sliver = 1 - std::cos(pi) - (1 - std::cos(t_row));  // sin on [3.14, pi] is below 0.5
    EXPECT_NEAR(value_at(r, "int.y[0]", t_row) + sliver, at_pi, 1e-8) << solver;
  }
}

nlohmann::json mass(const nlohmann::json& force_block, double t_final, double Fv = 0.0) {
  return {{"name", "mass"},
          {"blocks",
           {force_block, {{"name", "m"}, {"type", "sliding_mass"}, {"params", {{"m", 2.0}, {"Fc", 5.0}, {"Fv", Fv}}}}}},
          {"connections", {{{"from", "F.y"}, {"to", "m.F"}}}},
          {"simulation", {{"t_final", t_final}, {"rtol", 1e-10}, {"atol", 1e-12}, {"output_interval", 0.01}}},
          {"log", {"F.y", "m.x", "m.v"}}};
}

TEST(Events, MassPushedBelowCoulombStaysStuck) {
  auto r = run_with(mass({{"name", "F"}, {"type", "constant"}, {"params", {{"value", 3.0}}}}, 2.0, 1.0));
  ASSERT_TRUE(r.complete) << r.failure;
  for (std::size_t i = 0; i < r.rows(); ++i) {
    EXPECT_EQ(r.at(i, 1), 0.0);
    EXPECT_EQ(r.at(i, 2), 0.0);
  }
}

TEST(Events, MassPushedAboveCoulombSlidesWithTheAnalyticVelocity) {
  // 2 v' = 8 - 5 - 1.5 v: v = 2 (1 - exp(-0.75 t)).
  auto r = run_with(mass({{"name", "F"}, {"type", "constant"}, {"params", {{"value", 8.0}}}}, 3.0, 1.5));
  ASSERT_TRUE(r.complete) << r.failure;
  for (std::size_t i = 0; i < r.rows(); ++i)
    EXPECT_NEAR(r.at(i, 2), 2.0 * (1 - std::exp(-0.75 * r.times[i])), 1e-8) << r.times[i];
}

TEST(Events, MassUnderSinusoidalForceSticksAndSlipsAtTheAnalyticTimes) {
  // F = 8 sin(t), Fc = 5, m = 2, no viscous term. At rest until 8 sin t = 5:
  // t_b = asin(5/8). Then 2 v = 8 (cos t_b - cos t) - 5 (t - t_b) until v = 0 again at t_s
  // (solved here by bisection); there |F| = 8 sin(t_s) < 5, so it sticks until the force
  // reaches -5 at pi + t_b, and slides backwards.
  auto r = run_with(mass({{"name", "F"}, {"type", "sine"}, {"params", {{"amplitude", 8.0}}}}, 5.0));
  ASSERT_TRUE(r.complete) << r.failure;
  const double tb = std::asin(5.0 / 8.0);
  auto v = [&](double t) { return (8 * (std::cos(tb) - std::cos(t)) - 5 * (t - tb)) / 2; };
  double lo = 3.0, hi = 3.8;  // v > 0 at lo, < 0 at hi (and v > 0 on (t_b, lo])
  ASSERT_GT(v(lo), 0);
  ASSERT_LT(v(hi), 0);
  for (int k = 0; k < 200; ++k) (v(0.5 * (lo + hi)) > 0 ? lo : hi) = 0.5 * (lo + hi);
  const double ts = 0.5 * (lo + hi);
  ASSERT_LT(std::abs(8 * std::sin(ts)), 5.0) << "the analytic case sticks at t_s";
  const double pi = std::acos(-1.0);
  const auto ev = event_rows(r);
  ASSERT_GE(ev.size(), 3u);
  EXPECT_NEAR(ev[0], tb, 1e-8);
  EXPECT_NEAR(ev[1], ts, 1e-8);
  EXPECT_NEAR(ev[2], pi + tb, 1e-8);
  // Stuck between t_s and pi + t_b: the velocity is exactly zero.
  for (std::size_t i = 0; i < r.rows(); ++i)
    if (r.times[i] > ts + 1e-6 && r.times[i] < pi + tb - 1e-6) {
      EXPECT_EQ(r.at(i, 2), 0.0) << r.times[i];
    }
  EXPECT_NEAR(value_at(r, "m.v[0]", 1.5), v(1.5), 1e-8);
}

// The mismatched loop at two tolerances and with the smooth friction law.
SimulationResult run_fig7(const std::string& name, double rtol, const std::string& friction = "stick_slip") {
  nlohmann::json d = read_json("diagrams/" + name + ".json");
  d["simulation"]["rtol"] = rtol;
  d["simulation"]["output_interval"] = 1e-3;
  for (auto& b : d["blocks"])
    if (b["name"] == "plant") {
      b["params"]["friction"] = friction;
      b["params"]["v_eps"] = 1e-5;
    }
  return run_json(d);
}

class Figure7 : public ::testing::TestWithParam<std::string> {};

TEST_P(Figure7, RunsAtBothTolerancesWithBoundedEventsAndAgrees) {
  auto coarse = run_fig7(GetParam(), 1e-6);
  auto fine = run_fig7(GetParam(), 1e-8);
  auto smooth = run_fig7(GetParam(), 1e-8, "tanh");
  ASSERT_TRUE(coarse.complete) << coarse.failure;
  ASSERT_TRUE(fine.complete) << fine.failure;
  ASSERT_TRUE(smooth.complete) << smooth.failure;
  EXPECT_LT(coarse.state_events, 200);
  EXPECT_LT(fine.state_events, 200);
  EXPECT_GT(fine.state_events, 4) << "the friction switches inside the run";
  double scale = 0, d_tol = 0, d_smooth = 0;
  for (double t = 0.1; t < 5.0; t += 0.1)
    for (int i = 0; i < 2; ++i) {
      const std::string c = "tracking_error.y[" + std::to_string(i) + "]";
      scale = std::max(scale, std::abs(value_at(fine, c, t)));
      d_tol = std::max(d_tol, std::abs(value_at(fine, c, t) - value_at(coarse, c, t)));
      d_smooth = std::max(d_smooth, std::abs(value_at(fine, c, t) - value_at(smooth, c, t)));
    }
  // The tracking error is ~5e-7 here, below what rtol 1e-6 asks of q (|q| ~ 1 rad): the
  // coarse run is allowed an error of that order; it stays within a fifth of the signal.
  EXPECT_LT(d_tol, 0.2 * scale) << "rtol 1e-6 vs 1e-8, error scale " << scale;
  EXPECT_LT(d_smooth, 0.1 * scale) << "stick-slip vs tanh(qd / 1e-5), error scale " << scale;
}

INSTANTIATE_TEST_SUITE_P(Diagrams, Figure7,
                         ::testing::Values("fig7_mismatch_estimator45", "fig7_mismatch_estimator49"));

TEST(Events, Figure7ClaimsHold) {
  // (49): after the transients the error goes to zero; (45): it does not.
  auto r49 = run_fig7("fig7_mismatch_estimator49", 1e-8);
  auto r45 = run_fig7("fig7_mismatch_estimator45", 1e-8);
  ASSERT_TRUE(r49.complete && r45.complete);
  auto err = [](const SimulationResult& r, double t) {
    return std::hypot(value_at(r, "tracking_error.y[0]", t), value_at(r, "tracking_error.y[1]", t));
  };
  EXPECT_LT(10 * err(r49, 3.0), err(r45, 3.0));
  EXPECT_LT(10 * err(r49, 3.9), err(r45, 3.9));
}

TEST(Events, BlindSignFrictionIsWhatFails) {
  // Without events the sign() term makes the stiff loop chatter at qd = 0.
  nlohmann::json d = read_json("diagrams/fig7_mismatch_estimator49.json");
  d["simulation"]["output_interval"] = 1e-3;
  d["simulation"]["rtol"] = 1e-6;
  d["simulation"]["max_steps"] = 20000;  // fail fast: it would chatter on to the default limit
  for (auto& b : d["blocks"])
    if (b["name"] == "plant") {
      b["params"]["friction"] = "sign";
      b["params"]["v_eps"] = 1e-5;
    }
  auto r = run_json(d);
  EXPECT_FALSE(r.complete);
  // It chatters at the first velocity reversal: the step size collapses and CVODE runs
  // out of steps almost at once.
  EXPECT_THAT(r.failure, ::testing::HasSubstr("CV_TOO_MUCH_WORK"));
  EXPECT_THAT(r.failure, ::testing::HasSubstr("last step size"));
  EXPECT_LT(r.t_reached, 0.1);
}

}  // namespace
}  // namespace blocksim::testing
