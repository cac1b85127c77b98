// blocksim stability: the paper's Lyapunov checks, against closed forms.
#include <algorithm>
#include <complex>

#include <Eigen/Eigenvalues>

#include "framework/analysis/stability.hpp"
#include "tests/cli_support.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

LoadedDiagram load_json(const nlohmann::json& j) { return load_text(j.dump()); }

nlohmann::json& block_named(nlohmann::json& d, const std::string& name) {
  for (auto& b : d["blocks"])
    if (b["name"] == name) return b;
  throw std::runtime_error("no block " + name);
}

// (39) with the paper's P = p I: A1^T P + P A1 = p [[0, I - K1], [I - K1, -2 K2]], per joint
// the 2x2 [[0, a], [a, d]], a = p (1 - k1), d = -2 p k2, eigenvalues (d +- sqrt(d^2 + 4 a^2)) / 2:
// one of each sign, so it is indefinite.
TEST(Stability, ThePapersPOf1e6IDoesNotSatisfyTheLyapunovEquation39) {
  nlohmann::json d = read_json("diagrams/fig5_nmpc_estimator45.json");
  const LoadedDiagram l = load_json(d);
  const StabilityReport rep = stability_report(*l.diagram);
  ASSERT_EQ(rep.estimators.size(), 1u);
  const EstimatorCheck& e = rep.estimators[0];
  EXPECT_FALSE(e.negative_definite);
  EXPECT_FALSE(e.solved_from_q);
  const double p = 1e6, tau = 1e-3, k1 = 10 / (3 * tau * tau), k2 = 5 / (2 * tau);
  const double a = p * (1 - k1), dd = -2 * p * k2, r = std::sqrt(dd * dd + 4 * a * a);
  EXPECT_NEAR(e.eigenvalues.maxCoeff(), (dd + r) / 2, 1e-9 * r);
  EXPECT_NEAR(e.eigenvalues.minCoeff(), (dd - r) / 2, 1e-9 * r);
  EXPECT_GT(e.eigenvalues.maxCoeff(), 0.0);

  // P solved from (39) for Q = 2 I: A1^T P + P A1 = -Q, every eigenvalue -2.
  auto& est = block_named(d, "estimator");
  est["params"].erase("P");
  est["params"]["Q"] = 2.0;
  const StabilityReport solved = stability_report(*load_json(d).diagram);
  ASSERT_EQ(solved.estimators.size(), 1u);
  EXPECT_TRUE(solved.estimators[0].solved_from_q);
  EXPECT_TRUE(solved.estimators[0].negative_definite);
  for (double v : solved.estimators[0].eigenvalues) EXPECT_NEAR(v, -2.0, 1e-6);
}

std::vector<std::complex<double>> quadratic_roots(double b, double c) {  // s^2 + b s + c
  const std::complex<double> disc = std::sqrt(std::complex<double>(b * b - 4 * c));
  return {(-b + disc) / 2.0, (-b - disc) / 2.0};
}

// The composite A of (63) is block triangular: its poles are those of the tracking error,
// s^2 + K2 s + K1, and of the observer error, s^2 + h1 s + h2, once per joint.
TEST(Stability, TheCompositeSystemsPolesAreTheLawsAndTheObserversAndTheBoundFollows69) {
  nlohmann::json d = read_json("diagrams/fig5_nmpc_estimator45.json");
  block_named(d, "observer")["params"]["h1"] = 3000.0;
  block_named(d, "observer")["params"]["h2"] = 4e6;
  const LoadedDiagram l = load_json(d);
  const StabilityReport rep = stability_report(*l.diagram, 1.0);
  ASSERT_EQ(rep.composites.size(), 2u) << "B as printed in (60), and as (59) gives it";
  const double tau = 1e-3, k1 = 10 / (3 * tau * tau), k2 = 5 / (2 * tau);
  std::vector<std::complex<double>> want;
  for (int joint = 0; joint < 2; ++joint)
    for (auto roots : {quadratic_roots(k2, k1), quadratic_roots(3000.0, 4e6)})
      want.insert(want.end(), roots.begin(), roots.end());
  for (const auto& c : rep.composites) {
    EXPECT_TRUE(c.hurwitz);
    ASSERT_EQ(c.poles.size(), want.size());
    for (const auto& w : want) {
      double nearest = 1e300;
      for (const auto& p : c.poles) nearest = std::min(nearest, std::abs(p - w));
      EXPECT_LT(nearest, 1e-6 * std::abs(w)) << w;
    }
    EXPECT_LT(c.lyapunov_residual, 1e-6);
    EXPECT_GT(c.lambda_min_P, 0.0);
    EXPECT_DOUBLE_EQ(c.gamma_bound, 1.0 / (2 * c.lambda_max_P));
  }
  // Q = q I scales P by q: the bound on gamma does not depend on q.
  const StabilityReport scaled = stability_report(*l.diagram, 1e3);
  for (std::size_t i = 0; i < 2; ++i)
    EXPECT_NEAR(scaled.composites[i].gamma_bound, rep.composites[i].gamma_bound, 1e-6 * rep.composites[i].gamma_bound);
  // The two couplings give different P (H2 enters another row).
  EXPECT_GT(std::abs(rep.composites[0].lambda_max_P - rep.composites[1].lambda_max_P),
            1e-3 * rep.composites[1].lambda_max_P);

  // An observer gain of the wrong sign: the observer error grows, A is not Hurwitz.
  const Eigen::MatrixXd bad = composite_matrix(Eigen::Vector2d(k1, k1), Eigen::Vector2d(k2, k2), -10.0, 100.0);
  EXPECT_GT(bad.eigenvalues().real().maxCoeff(), 0.0);
}

TEST(Stability, TheCommandReportsBothChecks) {
  auto r = cli({"stability", source_path("diagrams/fig5_nmpc_estimator45.json")});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr("estimator (45) \"estimator\": P given"));
  EXPECT_THAT(r.out, ::testing::HasSubstr("NOT negative definite"));
  EXPECT_THAT(r.out, ::testing::HasSubstr("A is Hurwitz"));
  r = cli({"stability", source_path("diagrams/fig5_nmpc_estimator49.json"), "--json"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["estimators_45"].empty());
  ASSERT_EQ(j["composite"].size(), 2u);
  EXPECT_EQ(j["composite"][0]["law"], "controller/law");
  EXPECT_EQ(j["composite"][0]["observer"], "controller/observer");
  r = cli({"stability", source_path("diagrams/mass_spring_damper_pd.json")});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr("nothing to check"));
}

// On figure 2's run the observer error settles where e_obs1' = e_obs2 - h1 e_obs1 = 0 and
// e_obs2' = delta - h2 e_obs1 = 0: then |delta| / |e_obs| = h2 |e1| / (|e1| sqrt(1 + h1^2))
// ~ h2 / h1 = 1e4, eight orders of magnitude beyond the bound of (69).
TEST(Stability, TheRunsGammaIsAboutH2OverH1FarBeyondTheBound) {
  const LoadedDiagram l = load_json(read_json("diagrams/fig2_nmpc_no_compensation.json"));
  const StabilityReport rep = stability_report(*l.diagram, 1.0, l.spec.simulation, {1.0, 2.0, 3.0});
  ASSERT_EQ(rep.gammas.size(), 1u);
  const GammaEstimate& g = rep.gammas[0];
  EXPECT_TRUE(g.failure.empty()) << g.failure;
  EXPECT_EQ(g.plant, "plant");
  ASSERT_EQ(g.gamma.size(), 3u);
  for (double v : g.gamma) EXPECT_NEAR(v, 1e8 / std::sqrt(1.0 + 1e8), 1e-3 * 1e4);
  ASSERT_EQ(rep.composites.size(), 2u);
  for (const auto& c : rep.composites) EXPECT_GT(g.largest / c.gamma_bound, 1e6);
  // A time outside the run is refused by the command.
  auto r = cli({"stability", source_path("diagrams/fig2_nmpc_no_compensation.json"), "--times", "99"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("--times: 99 is outside (t_start, t_final]"));
}

}  // namespace
}  // namespace blocksim::testing
