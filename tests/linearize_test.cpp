// blocksim linearize: A, B, C, D of linear diagrams are their own matrices; a PD loop's
// are the closed form; a saturated limit stays saturated; the command writes what it says.
#include <complex>
#include <filesystem>

#include "framework/analysis/linearize.hpp"
#include "tests/cli_support.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

void expect_matrix_near(const Eigen::MatrixXd& got, const Eigen::MatrixXd& want, double rel, const char* what) {
  ASSERT_EQ(got.rows(), want.rows()) << what;
  ASSERT_EQ(got.cols(), want.cols()) << what;
  const double scale = std::max(1.0, want.cwiseAbs().maxCoeff());
  EXPECT_LE((got - want).cwiseAbs().maxCoeff(), rel * scale) << what << " =\n" << got << "\nexpected\n" << want;
}

TEST(Linearize, AStateSpaceBlockGivesBackItsOwnMatrices) {
  const Eigen::MatrixXd A = (Eigen::MatrixXd(3, 3) << -1, 2, 0, -3, -4, 1, 0.5, 0, -7).finished();
  const Eigen::MatrixXd B = (Eigen::MatrixXd(3, 2) << 1, 0, 0, 2, -1, 3).finished();
  const Eigen::MatrixXd C = (Eigen::MatrixXd(2, 3) << 1, 0, 1, 0, -2, 0).finished();
  const Eigen::MatrixXd D = (Eigen::MatrixXd(2, 2) << 0.5, 0, 0, -1).finished();
  auto rows = [](const Eigen::MatrixXd& M) {
    nlohmann::json r = nlohmann::json::array();
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      nlohmann::json row = nlohmann::json::array();
      for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
      r.push_back(row);
    }
    return r;
  };
  const nlohmann::json d = {
      {"name", "ss"},
      {"blocks",
       {{{"name", "u"}, {"type", "constant"}, {"params", {{"value", {0.3, -0.2}}}}},
        {{"name", "sys"},
         {"type", "state_space"},
         {"params", {{"A", rows(A)}, {"B", rows(B)}, {"C", rows(C)}, {"D", rows(D)}, {"x0", {1, -1, 2}}}}}}},
      {"connections", {{{"from", "u.y"}, {"to", "sys.u"}}}},
      {"simulation", {{"t_final", 1.0}}}};
  LoadedDiagram l = load_text(d.dump());
  const auto in = resolve_scalar_signals(*l.diagram, {"u.y"}, "--inputs");
  const auto out = resolve_scalar_signals(*l.diagram, {"sys.y"}, "--outputs");
  for (double t : {0.0, 0.7}) {
    const LinearModel m = linearize_at(*l.diagram, l.spec.simulation, t, in, out);
    expect_matrix_near(m.A, A, 1e-9, "A");
    expect_matrix_near(m.B, B, 1e-9, "B");
    expect_matrix_near(m.C, C, 1e-9, "C");
    expect_matrix_near(m.D, D, 1e-9, "D");
  }
  const LinearModel m = linearize_at(*l.diagram, l.spec.simulation, 0.0, in, out);
  EXPECT_EQ(m.states, (std::vector<std::string>{"sys.x[0]", "sys.x[1]", "sys.x[2]"}));
  EXPECT_EQ(m.inputs, (std::vector<std::string>{"u.y[0]", "u.y[1]"}));
  // Its poles are A's eigenvalues, all of them the state-space block's.
  ASSERT_FALSE(m.modes.empty());
  for (const auto& mode : m.modes) EXPECT_EQ(mode.blocks.front().first, "sys");
}

// The PD loop of diagrams/mass_spring_damper_pd.json: x'' = -4 x - 0.4 x' + u with
// u = 40 (r - x) - 8 x' while the +-20 limit is not reached.
TEST(Linearize, APdLoopIsTheClosedFormAndASaturatedLimitCutsTheLoop) {
  LoadedDiagram l = load_diagram(source_path("diagrams/mass_spring_damper_pd.json"), registry());
  const auto in = resolve_scalar_signals(*l.diagram, {"reference.y"}, "--inputs");
  const auto out = resolve_scalar_signals(*l.diagram, {"limit.y", "plant.y[0]"}, "--outputs");
  const LinearModel m = linearize_at(*l.diagram, l.spec.simulation, 0.5, in, out);
  expect_matrix_near(m.A, (Eigen::MatrixXd(2, 2) << 0, 1, -44, -8.4).finished(), 1e-8, "A");
  expect_matrix_near(m.B, (Eigen::MatrixXd(2, 1) << 0, 40).finished(), 1e-8, "B");
  expect_matrix_near(m.C, (Eigen::MatrixXd(2, 2) << -40, -8, 1, 0).finished(), 1e-8, "C");
  expect_matrix_near(m.D, (Eigen::MatrixXd(2, 1) << 40, 0).finished(), 1e-8, "D");
  // Just after the unit step the torque is at its +20 limit: held there, the loop is open.
  const LinearModel sat = linearize_at(*l.diagram, l.spec.simulation, 1.02, in, out);
  expect_matrix_near(sat.A, (Eigen::MatrixXd(2, 2) << 0, 1, -4, -0.4).finished(), 1e-7, "A saturated");
  expect_matrix_near(sat.B, Eigen::MatrixXd::Zero(2, 1), 1e-7, "B saturated");
}

TEST(Linearize, TheCommandWritesTheModelAndNamesBadSignals) {
  const auto dir = temp_dir("linearize");
  const std::string file = source_path("diagrams/fig5_nmpc_estimator49.json");
  auto r = cli({"linearize", file, "--at", "2", "--inputs", "disturbance.y", "--outputs", "tracking_error.y", "--out",
                dir.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr("controller/observer"));
  const auto j = nlohmann::json::parse(slurp(dir / "linearization.json"));
  const std::size_t n = j["states"].size();
  EXPECT_EQ(n, 4u + 4u + 2u) << "arm 4, observer 4, estimator 2";
  EXPECT_EQ(j["A"].size(), n);
  EXPECT_EQ(j["B"].size(), n);
  EXPECT_EQ(j["B"][0].size(), 2u);
  EXPECT_EQ(j["C"].size(), 2u);
  EXPECT_EQ(j["D"][0].size(), 2u);
  EXPECT_EQ(j["inputs"][1], "disturbance.y[1]");
  EXPECT_EQ(j["states"][0], "plant.x[0]");
  // The disturbance torque drives the arm's accelerations (B non-zero there) and reaches
  // the tracking error only through the arm's dynamics: D = 0.
  double largest_b = 0;
  for (const auto& row : j["B"])
    for (const auto& v : row) largest_b = std::max(largest_b, std::abs(v.get<double>()));
  EXPECT_GT(largest_b, 1e-3);
  for (const auto& row : j["D"])
    for (const auto& v : row) EXPECT_EQ(v.get<double>(), 0.0);
  r = cli({"linearize", file, "--inputs", "disturbance.yy"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err,
              ::testing::HasSubstr("--inputs: \"disturbance.yy\": block \"disturbance\" has no output port \"yy\""));
  r = cli({"linearize", file, "--outputs", "plant.y[7]"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("plant.y has 2 element(s)"));
  r = cli({"linearize", file, "--at", "99"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("--at: 99 is outside [t_start, t_final]"));
}

// The two-link arm under PD control with a constant set point r: at rest the PD torque
// holds the arm against gravity, Kp (r - q) = G(q) -- below the set point (gravity droop).
// G from the paper's equations (section 7), written out here, not taken from the block.
TEST(Linearize, TrimFindsTheArmsEquilibriumUnderPdControlAgainstGravity) {
  const double kp = 150.0, kd = 30.0;
  const Eigen::Vector2d r(0.6, -0.3);
  const nlohmann::json d = {{"name", "arm_pd"},
                            {"blocks",
                             {{{"name", "ref"}, {"type", "constant"}, {"params", {{"value", {r[0], r[1]}}}}},
                              {{"name", "arm"}, {"type", "two_link_arm"}, {"params", {{"q0", {0.1, 0.1}}}}},
                              {{"name", "e"}, {"type", "sum"}, {"params", {{"signs", "+-"}, {"size", 2}}}},
                              {{"name", "kp"}, {"type", "gain"}, {"params", {{"k", kp}, {"size", 2}}}},
                              {{"name", "kd"}, {"type", "gain"}, {"params", {{"k", -kd}, {"size", 2}}}},
                              {{"name", "u"}, {"type", "sum"}, {"params", {{"signs", "++"}, {"size", 2}}}}}},
                            {"connections",
                             {{{"from", "ref.y"}, {"to", "e.u1"}},
                              {{"from", "arm.y"}, {"to", "e.u2"}},
                              {{"from", "e.y"}, {"to", "kp.u"}},
                              {{"from", "arm.qd"}, {"to", "kd.u"}},
                              {{"from", "kp.y"}, {"to", "u.u1"}},
                              {{"from", "kd.y"}, {"to", "u.u2"}},
                              {{"from", "u.y"}, {"to", "arm.u"}}}},
                            {"simulation", {{"t_final", 1.0}}}};
  LoadedDiagram l = load_text(d.dump());
  const LinearModel m = linearize_at(*l.diagram, l.spec.simulation, 0.0, {}, {}, OperatingPoint{std::nullopt, true});
  ASSERT_TRUE(m.trim.has_value());
  EXPECT_LE(m.trim->residual, 1e-9);
  EXPECT_GE(m.trim->iterations, 1);
  const double m1 = 10, l1 = 1, lc1 = 0.5, m2 = 5, lc2 = 0.5, g = 9.81;  // the paper's arm
  const double q1 = m.x[0], q2 = m.x[1];
  const Eigen::Vector2d G((m1 * lc1 + m2 * l1) * g * std::cos(q1) + m2 * lc2 * g * std::cos(q1 + q2),
                          m2 * lc2 * g * std::cos(q1 + q2));
  EXPECT_NEAR(m.x[2], 0.0, 1e-9);
  EXPECT_NEAR(m.x[3], 0.0, 1e-9);
  EXPECT_LE((kp * (r - m.x.head<2>()) - G).cwiseAbs().maxCoeff(), 1e-7) << m.x.transpose();
  EXPECT_GT((r - m.x.head<2>()).norm(), 0.05) << "gravity pulls the arm off its set point";
  // Stable equilibrium: every pole in the left half plane.
  for (const auto& mode : m.modes) EXPECT_LT(mode.eigenvalue.real(), 0.0);

  // Without a controller holding it, a falling arm has no equilibrium near a torque that
  // cannot balance gravity: a clear error, not a wrong point.
  nlohmann::json loose = d;
  loose["blocks"][3]["params"]["k"] = 0.0;
  loose["blocks"][4]["params"]["k"] = 0.0;
  loose["blocks"][1]["params"]["Fv"] = 1.0;
  LoadedDiagram l2 = load_text(loose.dump());
  // With no torque the arm hangs down (q1 = -pi/2, q2 = 0): trim finds it from nearby.
  const Eigen::Vector4d near_down(-1.4, 0.1, 0, 0);
  const LinearModel down =
      linearize_at(*l2.diagram, l2.spec.simulation, 0.0, {}, {}, OperatingPoint{Eigen::VectorXd(near_down), true});
  EXPECT_NEAR(std::cos(down.x[0]), 0.0, 1e-9);
  EXPECT_NEAR(std::cos(down.x[0] + down.x[1]), 0.0, 1e-9);
  EXPECT_THROW(linearize_at(*l2.diagram, l2.spec.simulation, 0.0, {}, {}, OperatingPoint{Eigen::VectorXd(3), false}),
               InputError);
}

LinearModel siso(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& C) {
  LinearModel m;
  m.A = A;
  m.B = B;
  m.C = C;
  m.D = Eigen::MatrixXd::Zero(1, 1);
  m.inputs = {"u"};
  m.outputs = {"y"};
  return m;
}

// A first-order lag 1 / (tau s + 1): -3.01 dB and -45 degrees at 1/tau, -90 far above.
TEST(Linearize, AFirstOrderLagHasItsCornerAtOneOverTau) {
  const double tau = 0.05;
  const LinearModel m = siso(Eigen::MatrixXd::Constant(1, 1, -1 / tau), Eigen::MatrixXd::Constant(1, 1, 1 / tau),
                             Eigen::MatrixXd::Constant(1, 1, 1.0));
  const FrequencyResponse fr = frequency_response(m, 0, 0, {1e-3, 1 / tau, 1e6});
  EXPECT_NEAR(fr.magnitude_db[0], 0.0, 1e-6);
  EXPECT_NEAR(fr.magnitude_db[1], -10 * std::log10(2.0), 1e-9);
  EXPECT_NEAR(fr.phase_deg[1], -45.0, 1e-9);
  EXPECT_NEAR(fr.phase_deg[2], -90.0, 1e-2);
  EXPECT_FALSE(fr.phase_crossover.has_value());  // never reaches -180
}

// L(s) = K / (s (s + 1) (s + 2)): phase -180 at w = sqrt(2), where |L| = K / 6, so the gain
// margin is 20 log10(6 / K); with K = 2 the gain crossover solves w^2 (w^2 + 1) (w^2 + 4) = 4.
TEST(Linearize, MarginsOfAThirdOrderLoopAreTheClosedForm) {
  const double K = 2.0;
  // Controllable canonical form of K / (s^3 + 3 s^2 + 2 s).
  const Eigen::MatrixXd A = (Eigen::MatrixXd(3, 3) << 0, 1, 0, 0, 0, 1, 0, -2, -3).finished();
  const Eigen::MatrixXd B = (Eigen::MatrixXd(3, 1) << 0, 0, 1).finished();
  const Eigen::MatrixXd C = (Eigen::MatrixXd(1, 3) << K, 0, 0).finished();
  const FrequencyResponse fr = frequency_response(siso(A, B, C), 0, 0, log_frequencies(1e-2, 1e2, 300));
  ASSERT_TRUE(fr.phase_crossover.has_value());
  EXPECT_NEAR(*fr.phase_crossover, std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(*fr.gain_margin_db, 20 * std::log10(6 / K), 1e-9);
  ASSERT_TRUE(fr.gain_crossover.has_value());
  const double w = *fr.gain_crossover;
  EXPECT_NEAR(w * w * (w * w + 1) * (w * w + 4), K * K, 1e-9);
  // Phase there: -90 - atan(w) - atan(w / 2).
  EXPECT_NEAR(*fr.phase_margin_deg, 180 - 90 - (std::atan(w) + std::atan(w / 2)) * 180 / 3.14159265358979323846, 1e-7);
  EXPECT_NEAR(fr.phase_deg.front(), -90.0, 1.0);  // an integrator at low frequency
  EXPECT_THROW(log_frequencies(10, 1, 5), InputError);
}

TEST(Linearize, TheCommandTrimsAndWritesABodeTable) {
  const auto dir = temp_dir("linearize_bode");
  const std::string file = source_path("diagrams/mass_spring_damper_pd.json");
  // After the unit step at t = 1: x'' = -4 x - 0.4 x' + 40 (1 - x) - 8 x' rests at x = 40 / 44.
  auto r = cli({"linearize", file, "--at", "3", "--trim", "--inputs", "reference.y", "--outputs", "split.y1", "--bode",
                "--omega", "0.1", "100", "50", "--out", dir.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr("operating point: an equilibrium"));
  EXPECT_THAT(r.out, ::testing::HasSubstr("reference.y[0] -> split.y1[0]"));
  const auto j = nlohmann::json::parse(slurp(dir / "linearization.json"));
  EXPECT_LE(j["trim"]["residual"].get<double>(), 1e-9);
  EXPECT_NEAR(j["x"][0].get<double>(), 40.0 / 44.0, 1e-9);
  EXPECT_NEAR(j["x"][1].get<double>(), 0.0, 1e-9);
  ASSERT_EQ(j["margins"].size(), 1u);
  const std::string csv = slurp(dir / "bode.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "omega,mag_db reference.y[0] -> split.y1[0],phase_deg reference.y[0] -> split.y1[0]");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 51);
  // --plot draws bode.png from that table (gnuplot is installed by scripts/setup.sh).
  r = cli({"linearize", file, "--at", "3", "--inputs", "reference.y", "--outputs", "split.y1", "--bode", "--plot",
           "--out", dir.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_GT(std::filesystem::file_size(dir / "bode.png"), 1000u);
  EXPECT_THAT(slurp(dir / "bode.gp"), ::testing::HasSubstr("title 'reference.y[0] -> split.y1[0]'"));
  r = cli({"linearize", file, "--plot"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("--plot draws the Bode plot: it needs --bode and --out"));
  r = cli({"linearize", file, "--bode"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("--bode needs --inputs and --outputs"));
  r = cli({"linearize", file, "--state", "1", "2", "3"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("--state: the diagram has 2 states, got 3 values"));
}

// Figure 2's loop (NMPC law + observer, no estimator) linearized on its trajectory: the
// poles are the roots of s^2 + K2 s + K1 (tracking error, eq. 30) and s^2 + h1 s + h2
// (observer error, eq. 54), each once per joint; the pair at |s| = 1e4 belongs mostly to the
// observer, the slower pair to the plant (the law has no states).
TEST(Linearize, FigureTwosPolesAreTheLawsAndTheObserversQuadratics) {
  LoadedDiagram l = load_text(read_json("diagrams/fig2_nmpc_no_compensation.json").dump());
  const LinearModel m = linearize_at(*l.diagram, l.spec.simulation, 2.0, {}, {});
  const double tau = 1e-3, k1 = 10 / (3 * tau * tau), k2 = 5 / (2 * tau), h1 = 1e4, h2 = 1e8;
  auto root = [](double b, double c) { return (-b + std::sqrt(std::complex<double>(b * b - 4 * c))) / 2.0; };
  int law = 0, observer = 0;
  for (const auto& mode : m.modes) {
    ASSERT_TRUE(mode.pair);
    const std::complex<double> ev(mode.eigenvalue.real(), std::abs(mode.eigenvalue.imag()));
    if (std::abs(ev - root(h1, h2)) < 1e-4 * h1) {
      ++observer;
      EXPECT_EQ(mode.blocks.front().first, "observer");
    } else if (std::abs(ev - root(k2, k1)) < 1e-4 * k2) {
      ++law;
      EXPECT_EQ(mode.blocks.front().first, "plant");
    }
  }
  EXPECT_EQ(observer, 2) << "one observer pair per joint";
  EXPECT_EQ(law, 2) << "one tracking-error pair per joint";
}

}  // namespace
}  // namespace blocksim::testing
