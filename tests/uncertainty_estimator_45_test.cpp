// Estimator (45): the Lyapunov solution of eq. (39) and the update law (43).
#include "blocks/arm/uncertainty_estimator_45.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

TEST(UncertaintyEstimator45, LyapunovSolutionSatisfiesEq39) {
  auto blk = registry().create("uncertainty_estimator_45", {{"Q", 2.0}, {"tau_r", 0.1}});
  const auto& est = dynamic_cast<const blocks::UncertaintyEstimator45&>(*blk);
  const double K1 = 10.0 / (3 * 0.01), K2 = 25.0;
  Eigen::MatrixXd A1 = Eigen::MatrixXd::Zero(4, 4);
  A1.topRightCorner(2, 2).setIdentity();
  A1.bottomLeftCorner(2, 2) = -K1 * Eigen::MatrixXd::Identity(2, 2);
  A1.bottomRightCorner(2, 2) = -K2 * Eigen::MatrixXd::Identity(2, 2);
  const Eigen::MatrixXd& P = est.P();
  EXPECT_LT((A1.transpose() * P + P * A1 + 2.0 * Eigen::MatrixXd::Identity(4, 4)).norm(), 1e-9 * P.norm());
}

TEST(UncertaintyEstimator45, UpdateLawIsGammaInvDinvBtPe) {
  auto blk = registry().create("uncertainty_estimator_45", {{"P", 1e6}, {"Gamma", 2.0}});
  BlockHarness h(*blk);
  const Eigen::Vector2d q(0.4, 0.9), qd(0.1, -0.3), yr(0.41, 0.88), yrd(0.0, -0.2);
  h.set_input("q", q);
  h.set_input("qd", qd);
  h.set_input("yr", yr);
  h.set_input("yrd", yrd);
  // B^T P [e; e'] = 1e6 e' for P = 1e6 I; D0^-T = D0^-1.
  const Eigen::Vector2d expected = 0.5 * nominal_dinv(q) * (1e6 * (qd - yrd));
  EXPECT_LT((h.derivatives() - expected).norm(), 1e-9 * expected.norm());
}

TEST(UncertaintyEstimator45, RejectsMatricesThatAreNotPositiveDefinite) {
  expect_input_error([] { registry().create("uncertainty_estimator_45", {{"P", -1.0}}); }, {"P", "positive definite"});
  expect_input_error(
      [] {
        registry().create("uncertainty_estimator_45", {{"Gamma", {{1.0, 2.0}, {2.0, 1.0}}}});
      },
      {"Gamma", "positive definite"});
  expect_input_error([] { registry().create("uncertainty_estimator_45", {{"P", 1.0}, {"Q", 1.0}}); }, {"P", "Q"});
}

}  // namespace
}  // namespace blocksim::testing
