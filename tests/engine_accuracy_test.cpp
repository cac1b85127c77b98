// The engine against exact solutions: a ramp, the matrix exponential, a step's switching
// time, and the cost of stiffness.
#include <unsupported/Eigen/MatrixFunctions>

#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

std::string with_solver(const std::string& method, const std::string& opts) {
  return R"("simulation": {"t_final": 2, "output_interval": 0.1, "solver": ")" + method + "\"" + opts + "}";
}

TEST(EngineAccuracy, IntegratorOfAConstantIsARamp) {
  for (const char* method : {"bdf", "adams", "dirk", "erk", "rk4", "euler"}) {
    auto r = run_text(R"({"name": "ramp", "blocks": [
        {"name": "c", "type": "constant", "params": {"value": [2, -0.5]}},
        {"name": "x", "type": "integrator", "params": {"x0": [1, 0]}}],
      "connections": [{"from": "c.y", "to": "x.u"}], "log": ["x.y"], )" +
                      with_solver(method, R"(, "dt": 0.01)") + "}");
    ASSERT_TRUE(r.complete) << method << ": " << r.failure;
    for (std::size_t i = 0; i < r.rows(); ++i) {
      EXPECT_NEAR(r.at(i, 0), 1 + 2 * r.times[i], 1e-9) << method << " t=" << r.times[i];
      EXPECT_NEAR(r.at(i, 1), -0.5 * r.times[i], 1e-9) << method;
    }
  }
}

// x' = A x with complex eigenvalues against x(t) = expm(A t) x0.
void expect_matches_expm(const std::string& method, const std::string& opts, double tol) {
  Eigen::Matrix3d A;
  A << -0.5, 2.0, 0.0, -2.0, -0.5, 0.0, 0.0, 0.0, -3.0;
  const Eigen::Vector3d x0(1.0, 0.0, 2.0);
  auto r = run_text(R"({"name": "lin", "blocks": [
      {"name": "z", "type": "constant", "params": {"value": 0}},
      {"name": "ss", "type": "state_space", "params": {
        "A": [[-0.5, 2, 0], [-2, -0.5, 0], [0, 0, -3]], "B": [[0], [0], [0]],
        "C": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "x0": [1, 0, 2]}}],
    "connections": [{"from": "z.y", "to": "ss.u"}], "log": ["ss.y"], )" +
                    with_solver(method, opts) + "}");
  ASSERT_TRUE(r.complete) << r.failure;
  double worst = 0;
  for (std::size_t i = 0; i < r.rows(); ++i) {
    const Eigen::Matrix3d At = A * r.times[i];
    const Eigen::Vector3d exact = At.exp() * x0;
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(r.at(i, static_cast<std::size_t>(k)) - exact[k]));
  }
  EXPECT_LT(worst, tol) << method;
  EXPECT_GT(worst, 0.0) << method << ": suspiciously exact";
}

TEST(EngineAccuracy, LinearSystemMatchesMatrixExponentialBdf) {
  expect_matches_expm("bdf", R"(, "rtol": 1e-10, "atol": 1e-12)", 1e-8);
}
TEST(EngineAccuracy, LinearSystemMatchesMatrixExponentialAdams) {
  expect_matches_expm("adams", R"(, "rtol": 1e-10, "atol": 1e-12)", 1e-8);
}
// One-step methods control the error of each step, not the global one: at the same rtol
// their global error is larger than BDF's (measured: ESDIRK436 1.7e-7, Verner 6(5)
// 2.2e-8; Kvaerno 4(3) below 1e-8), still converging to expm.
TEST(EngineAccuracy, LinearSystemMatchesMatrixExponentialArkodeDirkAndErk) {
  expect_matches_expm("dirk", R"(, "rtol": 1e-10, "atol": 1e-12)", 1e-6);
  expect_matches_expm("dirk", R"(, "rtol": 1e-10, "atol": 1e-12, "table": "KVAERNO_4_2_3")", 1e-8);
  expect_matches_expm("erk", R"(, "rtol": 1e-10, "atol": 1e-12)", 1e-7);
  expect_matches_expm("erk", R"(, "rtol": 1e-10, "atol": 1e-12, "table": "VERNER_8_5_6")", 1e-7);
}
TEST(EngineAccuracy, LinearSystemMatchesMatrixExponentialRk4) {
  // RK4's global error ~ C h^4: h = 1e-3 gives ~1e-12 here.
  expect_matches_expm("rk4", R"(, "dt": 0.001)", 1e-10);
}

TEST(EngineAccuracy, StepSwitchTimeIsHitExactly) {
  // x' = step(t - 0.7037): x(t) = max(0, t - 0.7037). A solver stepping across the switch
  // blindly would smear it; the breakpoint makes the kink exact.
  for (const char* method : {"bdf", "adams", "dirk", "erk", "rk4"}) {
    auto r = run_text(R"({"name": "kink", "blocks": [
        {"name": "s", "type": "step", "params": {"time": 0.7037, "before": 0, "after": 1}},
        {"name": "x", "type": "integrator"}],
      "connections": [{"from": "s.y", "to": "x.u"}], "log": ["s.y", "x.y"], )" +
                      with_solver(method, R"(, "rtol": 1e-10, "atol": 1e-12, "dt": 0.01)") + "}");
    ASSERT_TRUE(r.complete) << r.failure;
    int at_switch = 0;
    for (std::size_t i = 0; i < r.rows(); ++i) {
      const double t = r.times[i];
      EXPECT_NEAR(r.at(i, 1), std::max(0.0, t - 0.7037), 1e-9) << method << " t=" << t;
      if (t == 0.7037) {
        // Two rows at the breakpoint: the value just before the jump, then after.
        EXPECT_EQ(r.at(i, 0), at_switch == 0 ? 0.0 : 1.0) << method;
        ++at_switch;
      }
    }
    EXPECT_EQ(at_switch, 2) << method;
    EXPECT_GE(r.stats.restarts, 1) << method;
  }
}

TEST(EngineAccuracy, BreakpointsOneUlpApartOrAtTheEndDoNotStopTheSolver) {
  // Two steps one ulp apart at 0.5, a third 1e-15 before t_final: CVODE cannot step
  // between them (CV_TOO_CLOSE); the engine merges them and the run completes exactly.
  const double t1 = 0.5, t2 = std::nextafter(0.5, 1.0), t3 = 1.0 - 1e-15;
  nlohmann::json d = nlohmann::json::parse(R"({"name": "close", "blocks": [
      {"name": "a", "type": "step", "params": {"before": 0, "after": 1}},
      {"name": "b", "type": "step", "params": {"before": 0, "after": 2}},
      {"name": "c", "type": "step", "params": {"before": 0, "after": 4}},
      {"name": "s", "type": "sum", "params": {"signs": "+++"}},
      {"name": "x", "type": "integrator"}],
    "connections": [{"from": "a.y", "to": "s.u1"}, {"from": "b.y", "to": "s.u2"}, {"from": "c.y", "to": "s.u3"},
                    {"from": "s.y", "to": "x.u"}],
    "simulation": {"t_final": 1, "output_interval": 0.25, "rtol": 1e-10, "atol": 1e-12}, "log": ["x.y"]})");
  d["blocks"][0]["params"]["time"] = t1;
  d["blocks"][1]["params"]["time"] = t2;
  d["blocks"][2]["params"]["time"] = t3;
  for (const char* method : {"bdf", "adams", "dirk", "erk"}) {
    d["simulation"]["solver"] = method;
    const SimulationResult r = run_text(d.dump());
    ASSERT_TRUE(r.complete) << method << ": " << r.failure;
    EXPECT_EQ(r.t_reached, 1.0);
    // x(1) = 1 (1 - t1) + 2 (1 - t2) + 4 (1 - t3)
    // DIRK's stages are Newton solves to a tolerance (2.4e-9 here), not exact.
    EXPECT_NEAR(r.at(r.rows() - 1, 0), (1 - t1) + 2 * (1 - t2) + 4 * (1 - t3),
                std::string(method) == "dirk" ? 1e-8 : 1e-9)
        << method;
  }
}

TEST(EngineAccuracy, StiffSystemBdfNeedsFarFewerEvaluationsThanRk4) {
  // Eigenvalues -1 and -1e4 over 10 s. RK4 is stable for h |lambda| < 2.785, so its
  // stable step is 2.5e-4 (40 000 steps, 160 000 evaluations); BDF follows the slow mode.
  const std::string d = R"({"name": "stiff", "blocks": [
      {"name": "z", "type": "constant"},
      {"name": "ss", "type": "state_space", "params": {
        "A": [[-1, 0], [0, -10000]], "B": [[0], [0]], "C": [[1, 0], [0, 1]], "x0": [1, 1]}}],
    "connections": [{"from": "z.y", "to": "ss.u"}], "log": ["ss.y"],
    "simulation": {"t_final": 10, "output_interval": 0.1, "solver": "SOLVER", "rtol": 1e-8, "atol": 1e-10, "dt": 2.5e-4}})";
  auto with = [&](const std::string& m) {
    std::string s = d;
    s.replace(s.find("SOLVER"), 6, m);
    return run_text(s);
  };
  auto bdf = with("bdf");
  auto rk4 = with("rk4");
  ASSERT_TRUE(bdf.complete) << bdf.failure;
  ASSERT_TRUE(rk4.complete) << rk4.failure;
  for (const auto* r : {&bdf, &rk4}) {
    const std::size_t last = r->rows() - 1;
    EXPECT_NEAR(r->at(last, 0), std::exp(-10.0), 1e-7);
    EXPECT_NEAR(r->at(last, 1), 0.0, 1e-7);
  }
  EXPECT_EQ(rk4.rhs_evals, 4 * 40000);
  EXPECT_LT(bdf.rhs_evals * 50, rk4.rhs_evals) << "bdf " << bdf.rhs_evals << " vs rk4 " << rk4.rhs_evals;
  // ARKODE: the L-stable ESDIRK follows the slow mode too; the explicit Dormand-Prince,
  // adaptive as it is, is held to the fast mode's stability limit like RK4.
  auto dirk = with("dirk");
  auto erk = with("erk");
  ASSERT_TRUE(dirk.complete && erk.complete) << dirk.failure << erk.failure;
  EXPECT_NEAR(dirk.at(dirk.rows() - 1, 0), std::exp(-10.0), 1e-7);
  EXPECT_NEAR(erk.at(erk.rows() - 1, 0), std::exp(-10.0), 1e-7);
  EXPECT_LT(dirk.stats.steps * 20, erk.stats.steps) << "dirk " << dirk.stats.steps << " vs erk " << erk.stats.steps;
  EXPECT_GT(erk.stats.steps, 10.0 * 10000 / 3.3 / 2) << "ERK's steps stay near its stability bound (|h lambda| ~ 3.3)";
}

TEST(EngineAccuracy, ExplicitEulerBeyondItsStableStepFailsClearly) {
  auto r = run_text(R"({"name": "stiff", "blocks": [
      {"name": "z", "type": "constant"},
      {"name": "ss", "type": "state_space", "params": {"A": [[-10000]], "B": [[0]], "C": [[1]], "x0": 1}}],
    "connections": [{"from": "z.y", "to": "ss.u"}],
    "simulation": {"t_final": 4, "solver": "euler", "dt": 2.1e-4}})");
  // |1 - 2.1| = 1.1 per step: the state overflows after about 7 400 steps.
  EXPECT_FALSE(r.complete);
  EXPECT_THAT(r.failure, ::testing::HasSubstr("block \"ss\" (state_space)"));
  EXPECT_GT(r.rows(), 1u) << "the rows before the failure are kept";
}

}  // namespace
}  // namespace blocksim::testing
