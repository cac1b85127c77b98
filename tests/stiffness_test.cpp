// The stiffness report: eigenvalues, stable steps, and the verdict, against closed forms.
#include "framework/analysis/stiffness.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

std::string linear(const std::string& A, const std::string& x0, double t_final, const std::string& extra = "") {
  return R"({"name": "lin", "blocks": [{"name": "z", "type": "constant"},
      {"name": "ss", "type": "state_space", "params": {"A": )" +
         A + R"(, "B": [[0], [0]], "C": [[1, 0]], "x0": )" + x0 +
         R"(}}], "connections": [{"from": "z.y", "to": "ss.u"}],
      "simulation": {"t_final": )" +
         std::to_string(t_final) + extra + "}}";
}

TEST(Stiffness, Figure5ObserverEigenvaluesAreTheRootsOfItsCharacteristicPolynomial) {
  LoadedDiagram d = load_diagram(source_path("diagrams/fig5_nmpc_estimator49.json"), registry());
  SimulationSettings s = d.spec.simulation;
  s.solver.rtol = 1e-10;
  const StiffnessReport rep = stiffness_report(*d.diagram, s, {1.0, 3.0});
  ASSERT_TRUE(rep.failure.empty()) << rep.failure;
  // s^2 + h1 s + h2 with h1 = 1e4, h2 = 1e8: -5000 +- 8660.25i.
  const std::complex<double> root(-5000.0, std::sqrt(1e8 - 2.5e7));
  for (const auto& p : rep.points) {
    double nearest = 1e300;
    for (const auto& l : p.eigenvalues) nearest = std::min(nearest, std::abs(l - root));
    EXPECT_LT(nearest, 0.02 * std::abs(root)) << "t = " << p.t;
    EXPECT_NEAR(p.spectral_radius, 1e4, 100);
    // and the NMPC law's: s^2 + K2 s + K1, K1 = 3.33e6, K2 = 2500.
    const std::complex<double> law(-1250.0, std::sqrt(10.0 / 3.0 * 1e6 - 1250.0 * 1250.0));
    nearest = 1e300;
    for (const auto& l : p.eigenvalues) nearest = std::min(nearest, std::abs(l - law));
    EXPECT_LT(nearest, 1e-3 * std::abs(law));
  }
  EXPECT_TRUE(rep.stiff);
  // Explicit Euler's limit for the observer pair: 2 * 5000 / 1e8 = 1e-4 s, the paper's step.
  EXPECT_NEAR(rep.euler_step, 1e-4, 2e-6);
}

// Participation: in a block-diagonal Jacobian each mode belongs wholly to the block whose
// states form its block; damping and natural frequency are those of the closed form.
TEST(Stiffness, ModesAreAttributedToTheBlocksWhoseStatesTakePartInThem) {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(3, 3);
  J.block(0, 0, 2, 2) << 0, 1, -100, -12;  // s^2 + 12 s + 100: -6 +- 8i, zeta 0.6, wn 10
  J(2, 2) = -0.5;                          // tau 2 s
  J(2, 0) = 3.0;                           // the slow state is driven by the pair, not back
  const auto modes = modes_of(J, {"pair", "pair", "slow"});
  ASSERT_EQ(modes.size(), 2u) << "the conjugate pair is one mode";
  EXPECT_TRUE(modes[0].pair);
  EXPECT_NEAR(modes[0].eigenvalue.real(), -6.0, 1e-9);
  EXPECT_NEAR(modes[0].eigenvalue.imag(), 8.0, 1e-9);
  EXPECT_NEAR(modes[0].damping, 0.6, 1e-9);
  EXPECT_NEAR(modes[0].natural_frequency, 10.0, 1e-9);
  EXPECT_NEAR(modes[0].time_constant, 1.0 / 6.0, 1e-9);
  ASSERT_FALSE(modes[0].blocks.empty());
  EXPECT_EQ(modes[0].blocks[0].first, "pair");
  EXPECT_NEAR(modes[0].blocks[0].second, 1.0, 1e-9) << "the slow state does not take part (lower triangular)";
  EXPECT_FALSE(modes[1].pair);
  EXPECT_NEAR(modes[1].time_constant, 2.0, 1e-9);
  EXPECT_EQ(modes[1].blocks[0].first, "slow");
  EXPECT_NEAR(modes[1].blocks[0].second, 1.0, 1e-9);
  // Coupled both ways the shares are split, and they add up to one.
  J(0, 2) = 50.0;
  double sum = 0;
  const auto coupled = modes_of(J, {"pair", "pair", "slow"});  // (a range-for over a temporary's member would dangle)
  for (const auto& [b, share] : coupled[1].blocks) sum += share;
  EXPECT_NEAR(sum, 1.0, 1e-9);
}

TEST(Stiffness, Figure5sFastPairBelongsToTheObserver) {
  LoadedDiagram d = load_diagram(source_path("diagrams/fig5_nmpc_estimator49.json"), registry());
  SimulationSettings s = d.spec.simulation;
  s.solver.rtol = 1e-10;
  const StiffnessReport rep = stiffness_report(*d.diagram, s, {2.0});
  ASSERT_EQ(rep.points.size(), 1u) << rep.failure;
  const Mode& fastest = rep.points[0].modes.front();
  EXPECT_NEAR(fastest.natural_frequency, 1e4, 100);  // sqrt(h2)
  EXPECT_NEAR(fastest.damping, 0.5, 0.01);           // h1 / (2 sqrt(h2))
  EXPECT_EQ(fastest.blocks.front().first, "controller/observer");
  EXPECT_GT(fastest.blocks.front().second, 0.5) << "most of the participation (the rest is the arm it observes)";
  const std::string text = rep.to_text();
  // Stiff by the run length (5 s x 1e4 1/s), not by the ratio (under 1e3): the verdict says
  // which rule decided.
  EXPECT_THAT(text, ::testing::StartsWith("stiffness: STIFF: spectral radius x run length "));
  EXPECT_THAT(text, ::testing::HasSubstr(" >= 1e4 (stiffness ratio "));
  EXPECT_THAT(text, ::testing::HasSubstr(" < 1e3)\n"));
  EXPECT_THAT(text, ::testing::HasSubstr("controller/observer"));
  EXPECT_THAT(text, ::testing::HasSubstr("damping"));
}

TEST(Stiffness, HarmonicOscillatorIsNotStiff) {
  LoadedDiagram d = load_text(linear("[[0, 1], [-4, 0]]", "[1, 0]", 10.0));
  const StiffnessReport rep = stiffness_report(*d.diagram, d.spec.simulation, {1.0, 5.0});
  EXPECT_FALSE(rep.stiff);
  EXPECT_THAT(rep.verdict(), ::testing::MatchesRegex("not stiff: stiffness ratio .* < 1e3 and spectral radius x run "
                                                     "length .* < 1e4"));
  ASSERT_EQ(rep.points.size(), 2u);
  for (const auto& l : rep.points[0].eigenvalues) {
    EXPECT_NEAR(l.real(), 0.0, 1e-6);
    EXPECT_NEAR(std::abs(l.imag()), 2.0, 1e-6);
  }
  EXPECT_EQ(rep.euler_step, 0.0) << "Euler grows an undamped oscillation at every step";
  EXPECT_NEAR(rep.rk4_step, 2 * std::sqrt(2.0) / 2.0, 1e-6) << "RK4 reaches 2 sqrt(2) on the imaginary axis";
}

TEST(Stiffness, StiffLinearSystemIsStiff) {
  LoadedDiagram d = load_text(linear("[[-1, 0], [0, -10000]]", "[1, 1]", 10.0));
  const StiffnessReport rep = stiffness_report(*d.diagram, d.spec.simulation, {1.0});
  EXPECT_TRUE(rep.stiff);
  EXPECT_NEAR(rep.stiffness_ratio, 1e4, 1.0);
  EXPECT_NEAR(rep.euler_step, 2e-4, 1e-9);
  EXPECT_NEAR(rep.rk4_step, 2.785293563e-4, 1e-8);  // RK4's real-axis limit 2.7853 / |lambda|
}

TEST(Stiffness, EulerJustAboveAndBelowItsStableStep) {
  const double lambda = -5000.0;  // Euler limit 2 / 5000 = 4e-4
  const Eigenvalues ev = {{lambda, 0.0}};
  const double h = euler_max_stable_step(ev);
  EXPECT_NEAR(h, 4e-4, 1e-15);
  auto run = [&](double dt) {
    return run_text(R"({"name": "lin", "blocks": [{"name": "z", "type": "constant"},
        {"name": "ss", "type": "state_space", "params": {"A": [[-5000]], "B": [[0]], "C": [[1]], "x0": 1}}],
        "connections": [{"from": "z.y", "to": "ss.u"}],
        "simulation": {"t_final": 4, "solver": "euler", "dt": )" +
                    fmt_number(dt) + "}}");
  };
  const auto below = run(0.99 * h), above = run(1.01 * h);
  EXPECT_TRUE(below.complete) << below.failure;
  EXPECT_LT(std::abs(below.at(below.rows() - 1, 0)), 1e-3) << "decays below the limit";
  EXPECT_FALSE(above.complete) << "blows up above the limit";
  EXPECT_THAT(above.failure, ::testing::HasSubstr("stability limit"));
}

}  // namespace
}  // namespace blocksim::testing
