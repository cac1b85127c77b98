// The claims of the paper's section 7, checked against values derived independently of
// the code (docs/paper.md, "Section 7's simulations, made exact"): quasi-steady errors
// from eq. (37) and the observer bias.
#include "blocks/arm/computed_torque_law.hpp"
#include "blocks/arm/high_gain_observer.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

constexpr double kK1 = 10.0 / 3.0 * 1e6, kK2 = 2500.0, kH1 = 1e4, kH2 = 1e8;
const Eigen::Vector2d kB(10.0, 10.0);

Eigen::Vector2d error_at(const SimulationResult& r, double t) {
  return {value_at(r, "tracking_error.y[0]", t), value_at(r, "tracking_error.y[1]", t)};
}
Eigen::Vector2d q_at(const SimulationResult& r, double t) {
  return {value_at(r, "plant.y[0]", t), value_at(r, "plant.y[1]", t)};
}

// Runs a shipped diagram (optionally at a tighter tolerance).
SimulationResult run_diagram(const std::string& name, double rtol = 1e-6) {
  nlohmann::json d = read_json("diagrams/" + name + ".json");
  d["simulation"]["rtol"] = rtol;
  d["simulation"]["output_interval"] = 1e-3;
  auto r = run_json(d);
  EXPECT_TRUE(r.complete) << name << ": " << r.failure;
  return r;
}

class PaperFigures : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fig2_ = new SimulationResult(run_diagram("fig2_nmpc_no_compensation"));
    fig5_49_ = new SimulationResult(run_diagram("fig5_nmpc_estimator49"));
    fig5_45_ = new SimulationResult(run_diagram("fig5_nmpc_estimator45"));
  }
  static void TearDownTestSuite() {
    delete fig2_;
    delete fig5_49_;
    delete fig5_45_;
  }
  static SimulationResult *fig2_, *fig5_49_, *fig5_45_;
};
SimulationResult* PaperFigures::fig2_ = nullptr;
SimulationResult* PaperFigures::fig5_49_ = nullptr;
SimulationResult* PaperFigures::fig5_45_ = nullptr;

TEST_F(PaperFigures, Fig2SteadyErrorWithObserverMatchesTheBiasFormula) {
  // e_ss = (1 + K1/h2 + K2 h1/h2) D0(q)^-1 b / K1   (docs/paper.md)
  // The constants above are the shipped diagram's gains and disturbance.
  {
    const LoadedDiagram d = load_diagram(source_path("diagrams/fig2_nmpc_no_compensation.json"), registry());
    const CompiledDiagram& cd = *d.diagram;
    const auto& law = dynamic_cast<const blocks::ComputedTorqueLaw&>(cd.block(cd.find_block("law")));
    const auto& obs = dynamic_cast<const blocks::HighGainObserver&>(cd.block(cd.find_block("observer")));
    EXPECT_DOUBLE_EQ(law.K1()[0], kK1);
    EXPECT_DOUBLE_EQ(law.K2()[1], kK2);
    EXPECT_DOUBLE_EQ(obs.h1(), kH1);
    EXPECT_DOUBLE_EQ(obs.h2(), kH2);
  }
  const double factor = 1 + kK1 / kH2 + kK2 * kH1 / kH2;
  for (double t : {2.0, 3.9}) {
    const Eigen::Vector2d expected = factor * nominal_dinv(q_at(*fig2_, t)) * kB / kK1;
    const Eigen::Vector2d e = error_at(*fig2_, t);
    for (int i = 0; i < 2; ++i)
      EXPECT_NEAR(e[i], expected[i], 0.05 * std::abs(expected[i])) << "t = " << t << " joint " << i;
  }
  // The magnitude docs/paper.md quotes at t = 3.9 s.
  EXPECT_NEAR(error_at(*fig2_, 3.9)[0], -9.6e-7, 0.05e-6);
  EXPECT_NEAR(error_at(*fig2_, 3.9)[1], 4.55e-6, 0.1e-6);
}

TEST_F(PaperFigures, Fig2SteadyErrorWithFullStateFeedbackIsDinvBOverK1) {
  nlohmann::json d = read_json("diagrams/fig2_nmpc_no_compensation.json");
  rewire(d, "law.q", "plant.y");
  rewire(d, "law.qd", "plant.qd");
  d["simulation"]["output_interval"] = 1e-3;
  auto r = run_json(d);
  ASSERT_TRUE(r.complete) << r.failure;
  for (double t : {2.0, 3.9}) {
    const Eigen::Vector2d expected = nominal_dinv(q_at(r, t)) * kB / kK1;  // eq. 37
    const Eigen::Vector2d e = error_at(r, t);
    for (int i = 0; i < 2; ++i)
      EXPECT_NEAR(e[i], expected[i], 0.05 * std::abs(expected[i])) << "t = " << t << " joint " << i;
  }
}

TEST_F(PaperFigures, Fig2ErrorVanishesWhenTheDisturbanceIsOff) {
  // Before 0.5 s (after the observer transient) and after 4 s the error is far smaller.
  const double on = error_at(*fig2_, 3.9).norm();
  EXPECT_LT(error_at(*fig2_, 0.45).norm(), 0.05 * on);
  EXPECT_LT(error_at(*fig2_, 4.9).norm(), 0.05 * on);
}

TEST_F(PaperFigures, Fig3TorqueStaysInsideTheLimitsAfterThePeaking) {
  const int c0 = fig2_->column("law.u[0]"), c1 = fig2_->column("law.u[1]");
  for (std::size_t i = 0; i < fig2_->rows(); ++i) {
    if (fig2_->times[i] < 0.01) continue;  // the observer's initial peaking
    EXPECT_LT(std::abs(fig2_->at(i, static_cast<std::size_t>(c0))), 500.0) << fig2_->times[i];
    EXPECT_LT(std::abs(fig2_->at(i, static_cast<std::size_t>(c1))), 500.0) << fig2_->times[i];
  }
}

TEST_F(PaperFigures, Fig5Estimator49RemovesTheSteadyError) {
  const double without = error_at(*fig2_, 3.9).norm();
  const double with49 = error_at(*fig5_49_, 3.9).norm();
  EXPECT_LT(100 * with49, without) << "with (49): " << with49 << ", without: " << without;
}

TEST_F(PaperFigures, Fig5Estimator49ErrorShrinksWithTheTolerance) {
  // What is left at rtol 1e-6 is integration error, not a steady error.
  auto tight = run_diagram("fig5_nmpc_estimator49", 1e-10);
  EXPECT_LT(error_at(tight, 3.9).norm(), 1e-9);
}

TEST_F(PaperFigures, Fig5Estimator45OnMeasuredStatesReducesButDoesNotRemoveIt) {
  const double without = error_at(*fig2_, 3.9).norm();
  const double with45 = error_at(*fig5_45_, 3.9).norm();
  EXPECT_LT(with45, 0.8 * without);
  EXPECT_GT(with45, 0.2 * without);
}

TEST_F(PaperFigures, Fig5Estimator45FedByEstimatesDrifts) {
  auto r = run_diagram("fig5_nmpc_estimator45_estimates");
  // It integrates the observer's velocity bias while b acts: the error grows far beyond
  // the uncompensated one.
  EXPECT_GT(error_at(r, 3.9).norm(), 100 * error_at(*fig2_, 3.9).norm());
}

TEST_F(PaperFigures, Fig5Estimator45LiteralWiringDiverges) {
  nlohmann::json d = read_json("diagrams/fig5_nmpc_estimator45_literal.json");
  d["simulation"]["output_interval"] = 1e-3;
  auto r = run_json(d);
  EXPECT_FALSE(r.complete);
  EXPECT_THAT(r.failure, ::testing::HasSubstr("diverges"));
  EXPECT_LT(r.t_reached, 1.0);
}

}  // namespace
}  // namespace blocksim::testing
