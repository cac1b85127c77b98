// The expression and ode blocks: maths against closed forms and against the C++ blocks they
// can replace, feedthrough from what the expressions read, events from declared zero
// crossings, and errors that name the block, the JSON path and the column.
#include <cmath>
#include <random>

#include "blocks/arm/two_link_arm.hpp"
#include "framework/analysis/jacobian_check.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

using nlohmann::json;

json one_block(const json& block, const json& sim = {{"t_final", 1.0}}) {
  return {{"name", "t"}, {"blocks", json::array({block})}, {"simulation", sim}};
}

TEST(OdeBlock, HarmonicOscillatorFollowsTheClosedForm) {
  // x'' = -w^2 x, x(0) = 1, v(0) = 0: x = cos(w t), v = -w sin(w t).
  const json d = one_block({{"name", "osc"},
                            {"type", "ode"},
                            {"params",
                             {{"states", {{"x", 1.0}, {"v", 0.0}}},
                              {"constants", {{"w", 3.0}}},
                              {"derivatives", {{"x", "v"}, {"v", "-w^2*x"}}}}}},
                           {{"t_final", 2.0}, {"rtol", 1e-11}, {"atol", 1e-13}, {"output_interval", 0.1}});
  const SimulationResult r = run_json(d);
  ASSERT_TRUE(r.complete) << r.failure;
  ASSERT_GT(r.rows(), 20u);
  for (std::size_t i = 0; i < r.rows(); ++i) {
    const double t = r.times[i];
    EXPECT_NEAR(r.at(i, static_cast<std::size_t>(r.column("osc.x[0]"))), std::cos(3 * t), 1e-8) << t;
    EXPECT_NEAR(r.at(i, static_cast<std::size_t>(r.column("osc.v[0]"))), -3 * std::sin(3 * t), 3e-8) << t;
  }
}

TEST(ExpressionBlock, ComputesItsOutputsFromTimeInputsConstantsAndDefinitions) {
  const auto b = registry().create(
      "expression",
      {{"inputs", {{"u", 2}, {"k", 1}}},
       {"constants", {{"a", 0.5}}},
       {"definitions", {"s = u[0] + u[1]", "s2 = s^2"}},
       {"outputs", {{"y", {"a*s2 + t", "k*u[1] - min(u[0], 0) + (t > 1 ? 10 : 0)"}}, {"z", "atan2(k, 2)"}}}});
  BlockHarness h(*b);
  h.set_input("u", Eigen::Vector2d(-1.5, 4.0));
  h.set_input("k", Eigen::VectorXd::Constant(1, 3.0));
  const Eigen::VectorXd y = h.output("y", 2.0);
  EXPECT_DOUBLE_EQ(y[0], 0.5 * 2.5 * 2.5 + 2.0);
  EXPECT_DOUBLE_EQ(y[1], 3.0 * 4.0 + 1.5 + 10);
  EXPECT_DOUBLE_EQ(h.output("z")[0], std::atan2(3.0, 2.0));
}

TEST(ExpressionBlock, FeedsThroughExactlyTheInputsItsExpressionsRead) {
  const auto b = registry().create(
      "expression", {{"inputs", {{"p", 1}, {"q", 2}, {"r", 1}}},
                     {"definitions", {"w = 2*r"}},
                     {"outputs", {{"only_t", "sin(t)"}, {"uses_q", {"q[1]", "1"}}, {"via_def", "w + p"}}}});
  auto feeds = [&](const std::string& port) {
    std::vector<std::string> names;
    for (int i : b->output_port(b->find_output(port)).feedthrough) names.push_back(b->input_port(i).name);
    std::sort(names.begin(), names.end());
    return names;
  };
  EXPECT_TRUE(feeds("only_t").empty());
  EXPECT_EQ(feeds("uses_q"), std::vector<std::string>{"q"});
  EXPECT_EQ(feeds("via_def"), (std::vector<std::string>{"p", "r"}));
}

// An expression output that does not read its input can close a loop (no algebraic loop),
// and one that reads it cannot.
TEST(ExpressionBlock, AnOutputThatDoesNotReadItsInputClosesALoop) {
  auto loop = [](const std::string& e) {
    return json{
        {"name", "loop"},
        {"blocks",
         {{{"name", "f"}, {"type", "expression"}, {"params", {{"inputs", {{"u", 1}}}, {"outputs", {{"y", e}}}}}},
          {{"name", "i"}, {"type", "integrator"}}}},
        {"connections", {{{"from", "f.y"}, {"to", "i.u"}}, {{"from", "i.y"}, {"to", "f.u"}}}},
        {"simulation", {{"t_final", 1.0}}}};
  };
  EXPECT_TRUE(run_json(loop("-u")).complete);  // through the integrator: fine
  const auto looped = [&] {
    json d = loop("cos(t)");
    d["blocks"][1] = {{"name", "g"}, {"type", "gain"}, {"params", {{"k", 2.0}}}};
    d["connections"] = {{{"from", "f.y"}, {"to", "g.u"}}, {{"from", "g.y"}, {"to", "f.u"}}};
    return d;
  }();
  const SimulationResult r = run_json(looped);  // f.y does not read f.u: no loop
  EXPECT_TRUE(r.complete);
  json algebraic = looped;
  algebraic["blocks"][0]["params"]["outputs"]["y"] = "cos(t) + 0*u";
  expect_input_error([&] { load_text(algebraic.dump()); }, {"algebraic loop"});
}

// The two-link arm written as expressions (diagrams/fig5_ode_plant_estimator49.json)
// against the C++ block, at random states and torques.
TEST(OdeBlock, TwoLinkArmAsExpressionsMatchesTheCppBlock) {
  const json d = read_json("diagrams/fig5_ode_plant_estimator49.json");
  json params;
  for (const auto& b : d["blocks"])
    if (b.value("name", "") == "plant") params = b["params"];
  ASSERT_FALSE(params.is_null());
  const auto ode = registry().create("ode", params);
  const auto arm = registry().create("two_link_arm", json::object());
  BlockHarness he(*ode), hc(*arm);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI), rate(-5, 5), torque(-200, 200);
  double worst = 0;
  for (int k = 0; k < 1000; ++k) {
    Eigen::VectorXd x(4);
    x << angle(rng), angle(rng), rate(rng), rate(rng);
    const Eigen::Vector2d u(torque(rng), torque(rng)), b(torque(rng) * 0.1, torque(rng) * 0.1);
    he.set_state(x);
    hc.set_state(x);
    he.set_input("u", u);
    hc.set_input("u", u);
    he.set_input("b", b);
    hc.set_input("b", b);
    hc.settle_modes();
    const Eigen::VectorXd fe = he.derivatives(), fc = hc.derivatives();
    worst = std::max(worst, (fe - fc).cwiseAbs().maxCoeff() / std::max(1.0, fc.cwiseAbs().maxCoeff()));
    EXPECT_EQ(he.output("x"), hc.output("x"));
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(OdeBlock, Figure5WithTheArmAsExpressionsRunsLikeTheCppPlant) {
  auto run = [](const std::string& file) {
    json d = read_json(file);
    d["simulation"]["rtol"] = 1e-10;
    d["simulation"]["atol"] = 1e-12;
    d["simulation"]["output_interval"] = 0.05;
    return run_json(d);
  };
  const SimulationResult e = run("diagrams/fig5_ode_plant_estimator49.json");
  const SimulationResult c = run("diagrams/fig5_nmpc_estimator49.json");
  ASSERT_TRUE(e.complete && c.complete);
  ASSERT_EQ(e.rows(), c.rows());
  for (const std::string s : {"plant.y[0]", "plant.y[1]", "plant.qd[0]", "plant.qd[1]"}) {
    double worst = 0;
    for (std::size_t i = 0; i < e.rows(); ++i)
      worst = std::max(worst, std::abs(e.at(i, static_cast<std::size_t>(e.column(s))) -
                                       c.at(i, static_cast<std::size_t>(c.column(s)))));
    EXPECT_LT(worst, s.find("qd") != std::string::npos ? 1e-7 : 1e-9) << s;
  }
}

// The relay oscillator x'' = -sign(x) from x = 1: parabolic arcs, zero crossings at
// (2k+1) sqrt(2), period 4 sqrt(2).
double relay_x(double t) {
  const double tau = std::sqrt(2.0);
  const double s = std::fmod(t + tau, 4 * tau);
  return s < 2 * tau ? 1 - (s - tau) * (s - tau) / 2 : -1 + (s - 3 * tau) * (s - 3 * tau) / 2;
}

json relay(bool events) {
  json p = {{"states", {{"x", 1.0}, {"v", 0.0}}},
            {"derivatives", {{"x", "v"}, {"v", events ? "-mode[0]" : "-sign(x)"}}}};
  if (events) p["zero_crossings"] = {"x"};
  return one_block({{"name", "relay"}, {"type", "ode"}, {"params", p}},
                   {{"t_final", 10.0}, {"rtol", 1e-10}, {"atol", 1e-12}, {"output_interval", 0.5}});
}

TEST(OdeBlock, DeclaredZeroCrossingsTurnARelayIntoExactEventsInsteadOfChattering) {
  const SimulationResult with = run_json(relay(true));
  const SimulationResult without = run_json(relay(false));
  ASSERT_TRUE(with.complete && without.complete);
  EXPECT_EQ(with.state_events, 4);  // at sqrt(2), 3 sqrt(2), 5 sqrt(2), 7 sqrt(2)
  EXPECT_EQ(without.state_events, 0);
  double err_with = 0, err_without = 0;
  const auto cw = static_cast<std::size_t>(with.column("relay.x[0]"));
  const auto cn = static_cast<std::size_t>(without.column("relay.x[0]"));
  for (std::size_t i = 0; i < with.rows(); ++i)
    err_with = std::max(err_with, std::abs(with.at(i, cw) - relay_x(with.times[i])));
  for (std::size_t i = 0; i < without.rows(); ++i)
    err_without = std::max(err_without, std::abs(without.at(i, cn) - relay_x(without.times[i])));
  EXPECT_LT(err_with, 1e-8);
  // Stepping blindly across the jump costs error-test failures at every crossing.
  EXPECT_LT(with.stats.steps * 3, without.stats.steps * 2)
      << with.stats.steps << " steps with events, " << without.stats.steps << " without";
  EXPECT_GT(without.stats.err_test_fails, with.stats.err_test_fails + 8);
}

// --- bad input: the block, the JSON path, the column ----------------------------------

json bad(const json& params) { return one_block({{"name", "f"}, {"type", "expression"}, {"params", params}}); }
json bad_ode(const json& params) { return one_block({{"name", "f"}, {"type", "ode"}, {"params", params}}); }

// A pendulum with a torque input and an output that reads both: its partial derivatives
// written out ("jacobian") against central differences of its own expressions.
json pendulum(const json& jacobian) {
  return {{"states", {{"x", {0.3, -0.2}}}},
          {"inputs", {{"u", 1}}},
          {"derivatives", {"x[1]", "-sin(x[0]) - 0.5*x[1] + u"}},
          {"outputs", {{"e", {"x[0]*x[0] + 2*u"}}}},
          {"jacobian", jacobian}};
}
const json kPendulumJacobian = json::parse(R"J({"x'/x": [["0", "1"], ["-cos(x[0])", "-0.5"]],
                                                "x'/u": [["0"], ["1"]],
                                                "e/x": [["2*x[0]", "0"]],
                                                "e/u": [["2"]]})J");

TEST(EquationJacobian, WrittenOutPartialDerivativesMatchCentralDifferences) {
  const auto b = registry().create("ode", pendulum(kPendulumJacobian));
  ASSERT_TRUE(b->has_jacobian());
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> U(-2, 2);
  for (int k = 0; k < 20; ++k) {
    const Eigen::Vector2d x(U(rng), U(rng));
    const std::vector<Eigen::VectorXd> u = {Eigen::VectorXd::Constant(1, U(rng))};
    const BlockJacobianCheck r = check_block_jacobian(*b, 0.0, x, u, Eigen::VectorXi());
    EXPECT_LT(r.max_error, 1e-8) << r.worst_part;
  }
  // A wrong entry is seen: d(x1')/d(x0) = +cos instead of -cos.
  json wrong = kPendulumJacobian;
  wrong["x'/x"][1][0] = "cos(x[0])";
  const auto w = registry().create("ode", pendulum(wrong));
  const BlockJacobianCheck r =
      check_block_jacobian(*w, 0.0, Eigen::Vector2d(0.3, 0.1), {Eigen::VectorXd::Constant(1, 0.5)}, Eigen::VectorXi());
  EXPECT_GT(r.max_error, 0.1);
  EXPECT_EQ(r.worst_part, "dxdot/dx");
  // Without "jacobian" the block has none (the engine differences it).
  json none = pendulum(nullptr);
  none.erase("jacobian");
  EXPECT_FALSE(registry().create("ode", none)->has_jacobian());
}

TEST(EquationJacobian, MissingPairsBadKeysAndShapesAreNamed) {
  auto jac_problem = [](const json& jac) { return problems(bad_ode(pendulum(jac)).dump()); };
  json j = kPendulumJacobian;
  j.erase("x'/u");
  Diagnostics d = jac_problem(j);
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/jacobian", "\"x'/u\" is missing (the expressions of x' read u)"))
      << dump(d);
  j = kPendulumJacobian;
  j["x/x"] = j["x'/x"];
  d = jac_problem(j);
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/jacobian/x~1x", "\"x\" is not an output")) << dump(d);
  j = kPendulumJacobian;
  j["x'/v"] = json::parse(R"([["0"], ["0"]])");
  d = jac_problem(j);
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/jacobian/x'~1v", "neither a state nor an input")) << dump(d);
  j = kPendulumJacobian;
  j["x'/x"] = json::parse(R"([["0", "1"]])");
  d = jac_problem(j);
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/jacobian/x'~1x", "must be 2 rows")) << dump(d);
  j = kPendulumJacobian;
  j["x'/x"][1] = json::parse(R"(["-cos(x[0]"])");
  d = jac_problem(j);
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/jacobian/x'~1x/1", "a row is a list of 2 expressions")) << dump(d);
  j = kPendulumJacobian;
  j["x'/x"][1][0] = "-cos(x[0]";
  d = jac_problem(j);
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/jacobian/x'~1x/1/0", "missing parenthesis")) << dump(d);
  j = kPendulumJacobian;
  j["xx"] = json::parse(R"([["0"]])");
  d = jac_problem(j);
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/jacobian/xx", "\"row/column\"")) << dump(d);
}

TEST(EquationErrors, UnknownNameGivesThePathTheColumnAndTheNamesThatExist) {
  const Diagnostics d = problems(bad({{"inputs", {{"q", 2}}}, {"outputs", {{"y", {"q[0]", "2*q[1] + zz"}}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/outputs/y/1", "column 10: unknown name \"zz\"")) << dump(d);
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/outputs/y/1", "q[0], q[1]")) << dump(d);
}

TEST(EquationErrors, SyntaxErrorsAssignmentsAndEmptyExpressions) {
  Diagnostics d = problems(bad({{"outputs", {{"y", "1 +* t"}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/outputs/y", "column 4: unexpected operator \"*\"")) << dump(d);
  d = problems(bad({{"outputs", {{"y", "sin(t"}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/outputs/y", "missing parenthesis")) << dump(d);
  d = problems(bad({{"inputs", {{"u", 1}}}, {"outputs", {{"y", "u = 2"}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/outputs/y", "column 3: '=' assigns")) << dump(d);
  d = problems(bad({{"outputs", {{"y", " "}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/outputs/y", "empty")) << dump(d);
  d = problems(bad({{"outputs", {{"y", "t, 2"}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/outputs/y", "one expression expected")) << dump(d);
  d = problems(bad({{"outputs", {{"y", "2 $ t"}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/outputs/y", "column 3: unexpected character '$'")) << dump(d);
  d = problems(bad({{"outputs", {{"y", "t\x01"}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/outputs/y", "column 2: unexpected character byte 1")) << dump(d);
  d = problems(bad({{"outputs", {{"y", 3}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/outputs/y", "a string or a list of strings")) << dump(d);
}

TEST(EquationErrors, DefinitionsNamesAndSizes) {
  // A definition reads only the ones before it.
  Diagnostics d = problems(bad({{"definitions", {"a = b + 1", "b = 2"}}, {"outputs", {{"y", "a"}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/definitions/0", "column 5: unknown name \"b\"")) << dump(d);
  d = problems(bad({{"definitions", {"a + 1"}}, {"outputs", {{"y", "t"}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/definitions/0", "name = expression")) << dump(d);
  d = problems(bad({{"inputs", {{"u", 1}}}, {"constants", {{"u", 1.0}}}, {"outputs", {{"y", "u"}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/constants/u", "taken")) << dump(d);
  d = problems(bad({{"constants", {{"sin", 1.0}}}, {"outputs", {{"y", "t"}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/constants/sin", "function")) << dump(d);
  d = problems(bad({{"inputs", {{"u", 0}}}, {"outputs", {{"y", "t"}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/inputs/u", "whole number from 1")) << dump(d);
  d = problems(bad(json::object()).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params", "outputs")) << dump(d);
}

TEST(EquationErrors, OdeStatesAndDerivativesMustMatch) {
  Diagnostics d = problems(bad_ode({{"states", {{"y", {1, 0}}}}, {"derivatives", {"-y[0]"}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/derivatives", "1 expressions for 2 states")) << dump(d);
  d = problems(bad_ode({{"states", {{"x", 1}, {"v", 0}}}, {"derivatives", {{"x", "v"}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/derivatives", "state \"v\" is missing")) << dump(d);
  d = problems(bad_ode({{"states", {{"x", 1}}}, {"derivatives", {{"x", "1"}, {"w", "2"}}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/derivatives/w", "not a state")) << dump(d);
  d = problems(bad_ode({{"states", {{"x", "one"}}}, {"derivatives", {"1"}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/states/x", "initial value")) << dump(d);
  d = problems(bad_ode({{"states", {{"x", 1}}}, {"derivatives", {"x*"}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/derivatives/0", "column 3")) << dump(d);
  d = problems(bad_ode({{"states", {{"x", 1}}}, {"derivatives", {"-x"}}, {"zero_crossings", {"x +"}}}).dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/zero_crossings/0", "unexpected end")) << dump(d);
}

}  // namespace
}  // namespace blocksim::testing

namespace blocksim::testing {
namespace {

// More expressions than muParser compiles at once (20000 characters): the group is split
// into chunks, each with the definitions it reads. Decoupled decays y_i' = -(i+1) s y_i
// (s a definition every chunk needs) from y_i(0) = 1: y_i(1) = exp(-(i+1) s), different
// for every i, so an expression evaluated into the wrong element shows.
TEST(OdeBlock, ALargeSystemIsSplitIntoChunksAndStaysExact) {
  const int n = 2500;
  json deriv = json::array();
  for (int i = 0; i < n; ++i) deriv.push_back("-" + std::to_string(i + 1) + "*s*y[" + std::to_string(i) + "]");
  const json d = {{"name", "chain"},
                  {"blocks",
                   {{{"name", "c"},
                     {"type", "ode"},
                     {"params",
                      {{"states", {{"y", std::vector<double>(n, 1.0)}}},
                       {"constants", {{"k", 1.0}}},
                       {"definitions", {"s = 1e-3*k"}},
                       {"derivatives", deriv}}}}}},
                  {"simulation", {{"t_final", 1.0}, {"solver", "rk4"}, {"dt", 1e-3}, {"output_interval", 0.5}}}};
  std::string all;
  for (const auto& e : deriv) all += e.get<std::string>() + ", ";
  ASSERT_GT(all.size(), 40000u);  // at least three chunks
  const SimulationResult r = run_json(d);
  ASSERT_TRUE(r.complete) << r.failure;
  ASSERT_EQ(r.x_final.size(), n);
  double worst = 0;
  for (int i = 0; i < n; ++i) worst = std::max(worst, std::abs(r.x_final[i] - std::exp(-(i + 1) * 1e-3)));
  EXPECT_LT(worst, 1e-12);
}

TEST(EquationErrors, OneExpressionTooLongForMuParserSaysSo) {
  std::string e = "t";
  while (e.size() < 25000) e += " + t";
  const Diagnostics d = problems(
      json{{"name", "t"}, {"blocks", {{{"name", "f"}, {"type", "expression"}, {"params", {{"outputs", {{"y", e}}}}}}}}}
          .dump());
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/outputs/y", "characters long")) << dump(d);
}

}  // namespace
}  // namespace blocksim::testing
