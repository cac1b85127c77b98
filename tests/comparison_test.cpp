// Solver comparison: convergence orders, the outputs of `blocksim compare`, and a
// configuration that fails.
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "app/commands.hpp"
#include "framework/analysis/comparison.hpp"
#include "tests/cli_support.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

// The free two-link arm under gravity: smooth and nonlinear, no events.
const char* kArm = R"({"name": "arm", "blocks": [
    {"name": "zero", "type": "constant", "params": {"value": [0, 0]}},
    {"name": "arm", "type": "two_link_arm", "params": {"q0": [0.3, -0.4], "qd0": [1.0, -0.5]}}],
  "connections": [{"from": "zero.y", "to": "arm.u"}], "log": ["arm.x"],
  "simulation": {"t_final": 1.0, "output_interval": 0.05}})";

double error_of(const std::string& config) {
  LoadedDiagram d = load_text(kArm);
  const SimulationSettings& base = d.spec.simulation;
  const Comparison c =
      compare_solvers(*d.diagram, d.spec.simulation, parse_solver_config("bdf:rtol=1e-13,atol=1e-14", base),
                      {parse_solver_config(config, base)});
  EXPECT_TRUE(c.rows[0].complete) << c.rows[0].failure;
  return c.rows[0].max_abs_error;
}

TEST(Comparison, Rk4IsFourthOrder) {
  const double e1 = error_of("rk4:dt=0.005"), e2 = error_of("rk4:dt=0.0025");
  EXPECT_NEAR(e1 / e2, 16.0, 3.0) << e1 << " " << e2;
}

TEST(Comparison, EulerIsFirstOrder) {
  const double e1 = error_of("euler:dt=0.001"), e2 = error_of("euler:dt=0.0005");
  EXPECT_NEAR(e1 / e2, 2.0, 0.2) << e1 << " " << e2;
}

TEST(Comparison, BdfErrorFallsWithTheTolerance) {
  const double e6 = error_of("bdf:rtol=1e-6,atol=1e-8"), e8 = error_of("bdf:rtol=1e-8,atol=1e-10"),
               e10 = error_of("bdf:rtol=1e-10,atol=1e-12");
  EXPECT_LT(e8, 0.2 * e6);
  EXPECT_LT(e10, 0.2 * e8);
}

TEST(Comparison, AFixedStepIsCheckedAgainstTheRunsOwnSpan) {
  SimulationSettings run;
  run.t_start = 0;
  run.t_final = 100;  // a step of 2 s is fine over 100 s (it was refused against 1 s)
  EXPECT_EQ(parse_solver_config("rk4:dt=2", run).settings.dt, 2.0);
  run.t_final = 0.5;  // and 0.8 s is longer than 0.5 s (it was accepted against 1 s)
  expect_input_error([&] { parse_solver_config("rk4:dt=0.8", run); }, {"rk4:dt=0.8", "larger than the time span"});
  // The same through the command line, with the diagram's span.
  namespace fs = std::filesystem;
  const fs::path dir = temp_dir("compare_span");
  fs::create_directories(dir);
  nlohmann::json arm = nlohmann::json::parse(kArm);
  arm["simulation"]["t_final"] = 0.5;
  std::ofstream(dir / "arm.json") << arm.dump();
  const auto r = cli({"compare", (dir / "arm.json").string(), "--solvers", "rk4:dt=0.8"});
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_THAT(r.err, ::testing::HasSubstr("larger than the time span")) << r.err;
  fs::remove_all(dir);
}

TEST(Comparison, BadConfigurationsAreInputErrors) {
  expect_input_error([] { parse_solver_config("rk5:dt=1", {}); }, {"rk5", "unknown solver"});
  expect_input_error([] { parse_solver_config("rk4:dt=-1", {}); }, {"dt", "-1"});
  expect_input_error([] { parse_solver_config("bdf:rtol=abc", {}); }, {"rtol must be a finite number", "abc"});
  expect_input_error([] { parse_solver_config("bdf:tolerance=1", {}); }, {"tolerance"});
  expect_input_error([] { parse_solver_config("bdf:jacobian=exact", {}); }, {"unknown jacobian", "exact"});
  expect_input_error([] { parse_solver_config("bdf:linear_solver=lu", {}); }, {"known: auto, dense, klu"});
  // The tuning options, each for its methods and range.
  expect_input_error([] { parse_solver_config("bdf:max_order=6", {}); }, {"bdf's max_order is from 1 to 5", "6"});
  expect_input_error([] { parse_solver_config("adams:max_order=13", {}); }, {"from 1 to 12"});
  expect_input_error([] { parse_solver_config("dirk:max_order=3", {}); }, {"max_order is for bdf and adams, not dirk"});
  expect_input_error([] { parse_solver_config("adams:stability_limit_detection=true", {}); },
                     {"stability_limit_detection is for bdf, not adams"});
  expect_input_error([] { parse_solver_config("bdf:stability_limit_detection=1", {}); },
                     {"stability_limit_detection must be true or false"});
  expect_input_error([] { parse_solver_config("erk:max_nonlinear_iters=4", {}); },
                     {"max_nonlinear_iters is for bdf, adams and dirk"});
  expect_input_error([] { parse_solver_config("dirk:nonlinear_conv_coef=-1", {}); },
                     {"nonlinear_conv_coef must be a finite number > 0"});
  expect_input_error([] { parse_solver_config("rk4:max_error_test_fails=3", {}); }, {"max_error_test_fails is for"});
  expect_input_error([] { parse_solver_config("dirk:predictor=4", {}); }, {"predictor is 0 (trivial)", "got 4"});
  expect_input_error([] { parse_solver_config("bdf:predictor=1", {}); }, {"predictor is for dirk, not bdf"});
  expect_input_error([] { parse_solver_config("bdf:max_order=2.5", {}); }, {"max_order must be a whole number"});
}

// A configuration starts from the diagram's solver settings; what belongs to the diagram's
// method alone (its table, max_order, ...) stays behind when a configuration changes method.
TEST(Comparison, MethodSpecificSettingsStayWithTheirMethod) {
  SimulationSettings run;
  SolverSettings& base = run.solver;
  base.method = "bdf";
  base.max_order = 4;
  base.stability_limit_detection = true;
  base.max_nonlinear_iters = 5;
  const SolverConfig same = parse_solver_config("bdf:rtol=1e-7", run);
  EXPECT_EQ(same.settings.max_order, 4);
  EXPECT_TRUE(same.settings.stability_limit_detection);
  const SolverConfig other = parse_solver_config("dirk", run);
  EXPECT_EQ(other.settings.max_order, 0);
  EXPECT_FALSE(other.settings.stability_limit_detection);
  EXPECT_EQ(other.settings.max_nonlinear_iters, 5);  // applies to dirk too
}

// max_order reaches CVODE: BDF held to order 1 (backward Euler) needs many more steps for
// the same tolerance than BDF up to order 5.
TEST(Comparison, MaxOrderReachesTheSolver) {
  const LoadedDiagram d = load_diagram(source_path("diagrams/stiff_linear.json"), registry(), source_tree_includes());
  SimulationSettings s = d.spec.simulation;
  s.solver = parse_solver_config("bdf:rtol=1e-6", s).settings;
  const SimulationResult five = simulate(*d.diagram, s);
  s.solver = parse_solver_config("bdf:rtol=1e-6,max_order=1", s).settings;
  const SimulationResult one = simulate(*d.diagram, s);
  s.solver = parse_solver_config("bdf:rtol=1e-6,max_order=2,stability_limit_detection=true", s).settings;
  const SimulationResult two = simulate(*d.diagram, s);
  ASSERT_TRUE(five.complete && one.complete && two.complete);
  EXPECT_GT(one.stats.steps, 5 * five.stats.steps);
  EXPECT_GT(one.stats.steps, two.stats.steps);
}

// profile=true times the parts of a run through a linear solver of blocksim's own in front
// of SUNDIALS' one: the run is the same to the last bit, and the parts add up to at most
// the whole.
TEST(Comparison, ProfilingTimesThePartsAndChangesNothing) {
  const LoadedDiagram d =
      load_diagram(source_path("diagrams/fig7_mismatch_estimator49.json"), registry(), source_tree_includes());
  for (const char* method : {"bdf", "dirk"}) {
    SimulationSettings s = d.spec.simulation;
    s.t_final = 1.0;
    s.output_interval = 0.1;
    s.solver = parse_solver_config(method, s).settings;
    const SimulationResult plain = simulate(*d.diagram, s);
    s.solver.profile = true;
    const SimulationResult timed = simulate(*d.diagram, s);
    ASSERT_TRUE(plain.complete && timed.complete) << method;
    EXPECT_EQ(plain.stats.steps, timed.stats.steps) << method;
    EXPECT_EQ(plain.x_final, timed.x_final) << method;
    EXPECT_LT(plain.stats.time_rhs_s, 0) << method;  // not measured
    const SolverStats& p = timed.stats;
    EXPECT_GT(p.time_rhs_s, 0) << method;
    EXPECT_GT(p.time_jacobian_s, 0) << method;
    EXPECT_GT(p.time_linear_setup_s, 0) << method;
    EXPECT_GT(p.time_linear_solve_s, 0) << method;
    EXPECT_GT(p.time_roots_s, 0) << method;  // the saturation's and the friction's crossings
    EXPECT_LE(p.time_rhs_s + p.time_jacobian_s + p.time_linear_setup_s + p.time_linear_solve_s + p.time_roots_s,
              timed.wall_time)
        << method;
    EXPECT_GT(p.linear_setups, 0) << method;
    EXPECT_TRUE(timed.stats.to_json().contains("profile"));
  }
  expect_input_error([] { parse_solver_config("rk4:profile=true", {}); }, {"profile is for bdf, adams, dirk and erk"});
}

TEST(Comparison, ConfigurationsChooseTheJacobianAndTheLinearSolver) {
  const SolverConfig c = parse_solver_config("bdf:rtol=1e-6,jacobian=dq", {});
  EXPECT_EQ(c.settings.jacobian, "dq");
  EXPECT_EQ(c.settings.linear_solver, "auto");
  const SolverConfig k = parse_solver_config("bdf:linear_solver=klu", {});
  EXPECT_EQ(k.settings.jacobian, "analytic");
  EXPECT_EQ(k.settings.linear_solver, "klu");
}

TEST(Comparison, CommandWritesEveryFileAndListsAFailingConfiguration) {
  namespace fs = std::filesystem;
  const fs::path out = fs::temp_directory_path() / "blocksim_compare_test";
  fs::remove_all(out);
  const std::string diagram = source_path("diagrams/stiff_linear.json");
  // Euler at dt = 3e-4 is beyond the -1e4 mode's limit (2e-4): it fails, the others do not.
  const char* argv[] = {"blocksim",      "compare",       diagram.c_str(),
                        "--solvers",     "bdf:rtol=1e-6", "rk4:dt=2e-4",
                        "euler:dt=3e-4", "--reference",   "bdf:rtol=1e-10,atol=1e-14",
                        "--out",         out.c_str(),     "--stiffness"};
  std::ostringstream o, e;
  const int rc = blocksim_main(static_cast<int>(std::size(argv)), argv, o, e);
  EXPECT_EQ(rc, 0) << e.str();
  for (const char* f : {"compare.md", "compare.csv", "compare.json", "work_precision.png", "error_over_time.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  std::ifstream in(out / "compare.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_EQ(j["configs"].size(), 3u);
  EXPECT_TRUE(j["configs"][0]["complete"].get<bool>());
  EXPECT_TRUE(j["configs"][1]["complete"].get<bool>());
  EXPECT_FALSE(j["configs"][2]["complete"].get<bool>());
  EXPECT_THAT(j["configs"][2]["failure"].get<std::string>(), ::testing::HasSubstr("stability limit"));
  EXPECT_TRUE(j["stiffness"]["stiff"].get<bool>());
  EXPECT_THAT(o.str(), ::testing::HasSubstr("FAILED"));
  std::ifstream md(out / "compare.md");
  std::stringstream mds;
  mds << md.rdbuf();
  EXPECT_THAT(mds.str(), ::testing::HasSubstr("euler:dt=3e-4"));
  EXPECT_THAT(mds.str(), ::testing::HasSubstr("## Stiffness"));
}

TEST(Comparison, AnRtolOverrideScalesTheAtolAndAnExplicitAtolIsKept) {
  SimulationSettings run;
  SolverSettings& base = run.solver;
  base.rtol = 1e-6;
  base.atol = 1e-8;
  EXPECT_DOUBLE_EQ(parse_solver_config("bdf:rtol=1e-12", run).settings.atol, 1e-14);
  EXPECT_DOUBLE_EQ(parse_solver_config("bdf:rtol=1e-12,atol=1e-9", run).settings.atol, 1e-9);
  EXPECT_DOUBLE_EQ(parse_solver_config("bdf", run).settings.atol, 1e-8);
}

TEST(Comparison, ARunThatFinishesWithALargeErrorIsInaccurateNotOk) {
  // A loose BDF run against a tight reference, with the threshold below its error.
  const auto out = std::filesystem::temp_directory_path() / "blocksim_compare_inaccurate";
  const std::string diagram = source_path("diagrams/stiff_linear.json");
  const char* argv[] = {"blocksim",   "compare",       diagram.c_str(), "--t-final",          "1",
                        "--solvers",  "bdf:rtol=1e-3", "bdf:rtol=1e-9", "--inaccurate-above", "1e-6",
                        "--no-plots", "--out",         out.c_str()};
  std::ostringstream o, e;
  ASSERT_EQ(blocksim_main(static_cast<int>(std::size(argv)), argv, o, e), 0) << e.str();
  std::ifstream in(out / "compare.json");
  const auto j = nlohmann::json::parse(in);
  ASSERT_EQ(j["configs"].size(), 2u);
  EXPECT_TRUE(j["configs"][0]["complete"].get<bool>());
  EXPECT_GT(j["configs"][0]["max_rel_error"].get<double>(), 1e-6);
  EXPECT_EQ(j["configs"][0]["verdict"], "inaccurate");
  EXPECT_LT(j["configs"][1]["max_rel_error"].get<double>(), 1e-6);
  EXPECT_EQ(j["configs"][1]["verdict"], "ok");
  EXPECT_THAT(o.str(), ::testing::HasSubstr("inaccurate"));
  EXPECT_THAT(o.str(), ::testing::HasSubstr("rtol 1e-12, atol 1e-14")) << "the reference's tolerances are printed";
  // A blown-up run that finished has no finite error: inaccurate too.
  ComparisonRow blown;
  blown.complete = true;
  blown.max_rel_error = std::numeric_limits<double>::infinity();
  EXPECT_EQ(blown.verdict(0.1), "inaccurate");
}

}  // namespace
}  // namespace blocksim::testing
