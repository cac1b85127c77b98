// The classic stiff test problems of diagrams/stiff/ against their references: the Test Set
// for IVP Solvers' published end points (HIRES, OREGO, VDPOL, ROBER at 1e11), SUNDIALS'
// cvRoberts_dns example output, and Robertson's conservation law. Also the settings they
// need: rows at listed instants, per-block absolute tolerances, significant digits in
// compare.
#include <cmath>

#include "framework/analysis/comparison.hpp"
#include "framework/loader/overrides.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

using nlohmann::json;

LoadedDiagram load_stiff(const std::string& name, const std::vector<std::string>& set = {}) {
  LoadOptions o;
  for (const auto& s : set) o.set.push_back(parse_override(s));
  return load_diagram(source_path("diagrams/stiff/" + name + ".json"), registry(), o);
}

// -log10 of the largest relative error of the end state against the diagram's reference.
double digits_at_end(const LoadedDiagram& d, const SimulationResult& r) {
  const ReferenceSolution& ref = d.spec.reference;
  EXPECT_TRUE(ref.given());
  EXPECT_EQ(ref.t, r.times.back());
  double worst = 0;
  for (const auto& [signal, xs] : ref.values)
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const int c = r.column(signal + "[" + std::to_string(i) + "]");
      EXPECT_GE(c, 0) << signal;
      if (c < 0) return 0;
      worst = std::max(worst, std::abs(r.at(r.rows() - 1, static_cast<std::size_t>(c)) - xs[i]) / std::abs(xs[i]));
    }
  return -std::log10(worst);
}

class StiffProblem : public ::testing::TestWithParam<std::string> {};

TEST_P(StiffProblem, EndPointAtRtol1e8AgreesWithTheReferenceToSixDigits) {
  std::vector<std::string> set = {"simulation.rtol=1e-8", "simulation.atol=1e-12"};
  // Robertson's y2 is 2e-13 at the end: its absolute tolerance must be far below that.
  if (GetParam() == "robertson")
    set = {"simulation.rtol=1e-8", "simulation.atol=1e-18", "simulation.state_atol={\"rober\": [1e-18, 1e-22, 1e-18]}"};
  const LoadedDiagram d = load_stiff(GetParam(), set);
  const SimulationResult r = simulate(*d.diagram, d.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  EXPECT_GE(digits_at_end(d, r), 6.0);
}

INSTANTIATE_TEST_SUITE_P(Diagrams, StiffProblem, ::testing::Values("hires", "orego", "van_der_pol", "robertson"));

// The Test Set's ROBER reference at t = 1e11 (published to 16 digits), independent of the
// reference blocksim's diagram carries at 4e10.
TEST(Robertson, TightRunMatchesTheTestSetReferenceAt1e11) {
  const LoadedDiagram d = load_stiff("robertson", {"simulation.t_final=1e11", "simulation.rtol=1e-10",
                                                   "simulation.state_atol={\"rober\": [1e-20, 1e-24, 1e-20]}"});
  const SimulationResult r = simulate(*d.diagram, d.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  ASSERT_EQ(r.times.back(), 1e11);
  const double published[3] = {0.2083340149701255e-07, 0.8333360770334713e-13, 0.9999999791665050};
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(r.x_final[i] / published[i], 1.0, 1e-7) << "y" << i + 1;
}

// SUNDIALS' cvRoberts_dns (examples/cvode/serial/cvRoberts_dns.out of SUNDIALS 6.4.1, as
// Debian's libsundials-dev ships it), printed with %14.6e.
struct Printed {
  double t, y[3];
};
const Printed kCvRobertsOut[] = {
    {4.0e-01, {9.851641e-01, 3.386242e-05, 1.480205e-02}}, {4.0e+00, {9.055097e-01, 2.240338e-05, 9.446793e-02}},
    {4.0e+01, {7.158017e-01, 9.185037e-06, 2.841892e-01}}, {4.0e+02, {4.505360e-01, 3.223271e-06, 5.494608e-01}},
    {4.0e+03, {1.832299e-01, 8.944378e-07, 8.167692e-01}}, {4.0e+04, {3.898902e-02, 1.622006e-07, 9.610108e-01}},
    {4.0e+05, {4.936383e-03, 1.984224e-08, 9.950636e-01}}, {4.0e+06, {5.168093e-04, 2.068293e-09, 9.994832e-01}},
    {4.0e+07, {5.202440e-05, 2.081083e-10, 9.999480e-01}}, {4.0e+08, {5.201061e-06, 2.080435e-11, 9.999948e-01}},
    {4.0e+09, {5.258603e-07, 2.103442e-12, 9.999995e-01}}, {4.0e+10, {6.934511e-08, 2.773804e-13, 9.999999e-01}}};

TEST(Robertson, WithTheExampleSettingsReproducesCvRobertsDns) {
  // BDF, rtol 1e-4, atol (1e-8, 1e-14, 1e-6), the example's Jacobian written out. The
  // example calls CVode(tout) in CV_NORMAL mode: CVODE steps past each output time and
  // interpolates back, the last one (4e10) included; a run to 4e11 does the same at 4e10
  // (a run that ends at 4e10 stops exactly there, one step shorter, see below).
  const LoadedDiagram d = load_stiff("robertson", {"simulation.t_final=4e11"});
  const SimulationResult r = simulate(*d.diagram, d.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  EXPECT_EQ(r.stats.jacobian, "analytic");
  EXPECT_EQ(r.stats.jacobian_block_evals, 0) << "the block's own derivatives, no differences";
  ASSERT_GE(r.rows(), 13u);
  for (std::size_t k = 0; k < 12; ++k) {
    const Printed& p = kCvRobertsOut[k];
    EXPECT_EQ(r.times[k + 1], p.t);
    for (int i = 0; i < 3; ++i)
      // To the example's 7 printed digits (half a unit of the last one).
      EXPECT_NEAR(r.at(k + 1, static_cast<std::size_t>(i)), p.y[i],
                  0.5e-6 * std::pow(10.0, std::floor(std::log10(std::abs(p.y[i])))))
          << "t = " << p.t << ", y" << i + 1;
  }
}

TEST(Robertson, TheDiagramAsShippedIsAsAccurateAsItsTolerancesAsk) {
  const LoadedDiagram d = load_stiff("robertson");  // ends at 4e10 exactly
  const SimulationResult r = simulate(*d.diagram, d.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  ASSERT_EQ(r.rows(), 13u);  // t = 0, then exactly the 12 output times
  const double atol[3] = {1e-8, 1e-14, 1e-6};
  const LoadedDiagram tight =
      load_stiff("robertson", {"simulation.rtol=1e-10", "simulation.state_atol={\"rober\": [1e-20, 1e-24, 1e-20]}"});
  const SimulationResult truth = simulate(*tight.diagram, tight.spec.simulation);
  ASSERT_TRUE(truth.complete) << truth.failure;
  ASSERT_EQ(truth.rows(), 13u);
  for (std::size_t k = 1; k < 13; ++k)
    for (int i = 0; i < 3; ++i) {
      const double y = truth.at(k, static_cast<std::size_t>(i));
      EXPECT_LE(std::abs(r.at(k, static_cast<std::size_t>(i)) - y), 10 * (1e-4 * std::abs(y) + atol[i]))
          << "t = " << r.times[k] << ", y" << i + 1;
    }
  // The last row is the step that ends at 4e10, not an interpolation past it: it differs
  // from the example's (6.934511e-08) in the second digit, as much as rtol 1e-4 allows there.
  EXPECT_GT(std::abs(r.at(12, 0) - kCvRobertsOut[11].y[0]), 1e-10);
}

TEST(Robertson, TightRunMatchesTheTrueSolutionWhereTheExampleIsOffInTheFourthDigit) {
  const LoadedDiagram d =
      load_stiff("robertson", {"simulation.rtol=1e-10", "simulation.state_atol={\"rober\": [1e-20, 1e-24, 1e-20]}"});
  const SimulationResult r = simulate(*d.diagram, d.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  EXPECT_GE(digits_at_end(d, r), 7.0);
  // The example's y1 at 4e3 (rtol 1e-4) differs from the true value in the fourth digit.
  const double y1 = r.at(5, 0);
  ASSERT_EQ(r.times[5], 4e3);
  EXPECT_GT(std::abs(y1 - kCvRobertsOut[4].y[0]) / y1, 1e-5);
  EXPECT_LT(std::abs(y1 - 0.18320225778) / y1, 1e-8);  // the reference run (BDF 1e-12, Radau)
}

// ARKODE's ESDIRK with its default Newton settings crawls through Robertson's kinetics
// (tens of thousands of steps at rtol 1e-6); with those of SUNDIALS' ark_robertson example
// (8 iterations, convergence coefficient 1e-7, 20 error test failures, maximum-order
// predictor) it takes a few hundred, and is as accurate as its tolerance.
TEST(Robertson, DirkWithArkRobertsonsNewtonSettingsTakesAFractionOfTheSteps) {
  const LoadedDiagram d = load_stiff("robertson");
  SimulationSettings s = d.spec.simulation;
  s.solver.method = "dirk";
  s.solver.rtol = 1e-6;
  set_atol(s, 1e-10);  // the per-species tolerances scale with it, as compare's rtol= does
  const SimulationResult a = simulate(*d.diagram, s);
  s.solver.max_nonlinear_iters = 8;
  s.solver.nonlinear_conv_coef = 1e-7;
  s.solver.max_error_test_fails = 20;
  s.solver.predictor = 1;
  const SimulationResult b = simulate(*d.diagram, s);
  ASSERT_TRUE(b.complete) << b.failure;
  EXPECT_GE(digits_at_end(d, b), 3.0);
  if (a.complete) {
    EXPECT_GT(a.stats.steps, 10 * b.stats.steps);
  }
  EXPECT_GT(b.stats.newton_iters, 0);
}

TEST(Robertson, MassIsConservedToTheToleranceAlongTheRun) {
  const LoadedDiagram d =
      load_stiff("robertson", {"simulation.output_times={\"log_from\": 1e-6, \"to\": 4e10, \"per_decade\": 4}"});
  const SimulationResult r = simulate(*d.diagram, d.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  ASSERT_GT(r.rows(), 60u);
  double worst = 0;
  for (std::size_t k = 0; k < r.rows(); ++k)
    worst = std::max(worst, std::abs(r.at(k, 0) + r.at(k, 1) + r.at(k, 2) - 1));
  EXPECT_LT(worst, 1e-6);  // rtol 1e-4: BDF keeps linear invariants up to its Newton error
}

TEST(OutputTimes, RowsAtExactlyTheListedAndLogSpacedInstants) {
  const LoadedDiagram d = load_stiff("robertson");
  const std::vector<double>& t = d.spec.simulation.output_times;
  ASSERT_EQ(t.size(), 12u);
  for (int k = 0; k < 12; ++k)
    EXPECT_EQ(t[static_cast<std::size_t>(k)], std::strtod(("4e" + std::to_string(k - 1)).c_str(), nullptr));
  // A list, with t_final not in it: its row comes anyway.
  json j = {
      {"name", "x"},
      {"blocks", {{{"name", "e"}, {"type", "ode"}, {"params", {{"states", {{"x", 1.0}}}, {"derivatives", {"-x"}}}}}}},
      {"simulation", {{"t_final", 3.0}, {"rtol", 1e-10}, {"atol", 1e-12}, {"output_times", {0.1, 0.25, 1.7}}}}};
  const SimulationResult r = run_json(j);
  ASSERT_TRUE(r.complete);
  EXPECT_EQ(r.times, (std::vector<double>{0.0, 0.1, 0.25, 1.7, 3.0}));
  for (std::size_t k = 0; k < r.rows(); ++k) EXPECT_NEAR(r.at(k, 0), std::exp(-r.times[k]), 1e-8);
  // A linear range.
  j["simulation"]["output_times"] = {{"from", 1.0}, {"to", 3.0}, {"num", 5}};
  EXPECT_EQ(run_json(j).times, (std::vector<double>{0.0, 1.0, 1.5, 2.0, 2.5, 3.0}));
}

TEST(OutputTimes, BadListsAreReportedWhereTheyAre) {
  json j = {
      {"name", "x"},
      {"blocks", {{{"name", "e"}, {"type", "ode"}, {"params", {{"states", {{"x", 1.0}}}, {"derivatives", {"-x"}}}}}}},
      {"simulation", {{"t_final", 3.0}, {"output_times", {0.1, 0.1}}}}};
  EXPECT_TRUE(has_problem(problems(j.dump()), "/simulation/output_times/1", "must increase"));
  j["simulation"]["output_times"] = {1.0, 4.0};
  EXPECT_TRUE(has_problem(problems(j.dump()), "/simulation/output_times/1", "outside [t_start, t_final]"));
  j["simulation"]["output_times"] = {{"log_from", 0.0}, {"to", 3.0}, {"per_decade", 2}};
  EXPECT_TRUE(has_problem(problems(j.dump()), "/simulation/output_times", "0 < log_from < to"));
  j["simulation"]["output_times"] = {{"log_from", 0.1}, {"to", 3.0}, {"per_decde", 2}};
  EXPECT_TRUE(has_problem(problems(j.dump()), "/simulation/output_times/per_decde", "unknown key"));
  j["simulation"]["output_times"] = {1.0};
  j["simulation"]["output_interval"] = 0.5;
  EXPECT_TRUE(has_problem(problems(j.dump()), "/simulation/output_times", "not both"));
}

TEST(StateAtol, UnknownBlocksAndWrongSizesAreReported) {
  json j = {{"name", "x"},
            {"blocks",
             {{{"name", "e"},
               {"type", "ode"},
               {"params", {{"states", {{"x", {1.0, 2.0}}}}, {"derivatives", {"-x[0]", "-x[1]"}}}}}}},
            {"simulation", {{"t_final", 1.0}, {"state_atol", {{"f", 1e-9}}}}}};
  EXPECT_TRUE(has_problem(problems(j.dump()), "/simulation/state_atol/f", "no block \"f\""));
  j["simulation"]["state_atol"] = {{"e", {1e-9, 1e-9, 1e-9}}};
  EXPECT_TRUE(
      has_problem(problems(j.dump()), "/simulation/state_atol/e", "3 tolerances for block \"e\", which has 2 states"));
  j["simulation"]["state_atol"] = {{"e", -1.0}};
  EXPECT_TRUE(has_problem(problems(j.dump()), "/simulation/state_atol/e", "number > 0"));
}

// A per-state tolerance changes what CVODE is asked for: a loose one on the small species
// loses its digits, and the default scalar atol of 1e-8 loses Robertson's y2 altogether.
TEST(StateAtol, ReachesTheSolver) {
  auto y2_digits = [](const std::vector<std::string>& set) {
    const LoadedDiagram d = load_stiff("robertson", set);
    const SimulationResult r = simulate(*d.diagram, d.spec.simulation);
    return -std::log10(std::abs(r.x_final[1] - 2.0833381780e-13) / 2.0833381780e-13);
  };
  const double tight = y2_digits({"simulation.rtol=1e-8", "simulation.state_atol={\"rober\": [1e-18, 1e-22, 1e-18]}"});
  const double scalar = y2_digits({"simulation.rtol=1e-8", "simulation.state_atol={\"rober\": 1e-8}"});
  EXPECT_GT(tight, 6.0);
  EXPECT_LT(scalar, 2.0);
}

TEST(CompareWithReference, ReportsSignificantDigitsThatGrowWithTheTolerance) {
  const LoadedDiagram d = load_stiff("hires");
  SolverConfig ref = parse_solver_config("bdf:rtol=1e-12,atol=1e-14", d.spec.simulation);
  std::vector<SolverConfig> configs = {parse_solver_config("bdf:rtol=1e-4", d.spec.simulation),
                                       parse_solver_config("bdf:rtol=1e-8", d.spec.simulation)};
  const Comparison c = compare_solvers(*d.diagram, d.spec.simulation, ref, configs, {}, {}, &d.spec.reference);
  ASSERT_EQ(c.rows.size(), 2u);
  EXPECT_GT(c.rows[0].scd, 2.0);
  EXPECT_LT(c.rows[0].scd, 4.0);
  EXPECT_GT(c.rows[1].scd, 6.0);
  EXPECT_GT(c.reference.scd, 8.5);  // the reference values have about ten digits
  // The same digits as a run of that configuration measured here, from its end state.
  SimulationSettings s = d.spec.simulation;
  s.solver = configs[1].settings;
  const SimulationResult r = simulate(*d.diagram, s);
  EXPECT_NEAR(c.rows[1].scd, digits_at_end(d, r), 1e-9);
  EXPECT_THAT(c.to_text(), ::testing::HasSubstr("Test Set for IVP Solvers"));
  EXPECT_TRUE(c.to_json()["configs"][1].contains("scd"));
}

}  // namespace
}  // namespace blocksim::testing
