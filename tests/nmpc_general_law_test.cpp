// The general-cost NMPC law (34): Pi of eq. (32) against quadrature, and the reduction to
// law (30) when R = 0.
#include "blocks/arm/nmpc_general_law.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

TEST(NmpcGeneralLaw, PiMatchesNumericalQuadrature) {
  Eigen::MatrixXd Q(2, 2);
  Q << 2.0, 0.3, 0.3, 1.0;
  const double tau = 0.7;
  const Eigen::MatrixXd Pi = blocks::NmpcGeneralLaw::pi_matrix(Q, tau);
  // Composite Simpson on T(s)^T Q T(s), T = [I, s I, s^2/2 I].
  const int N = 2000;
  Eigen::MatrixXd integral = Eigen::MatrixXd::Zero(6, 6);
  for (int k = 0; k <= N; ++k) {
    const double s = tau * k / N;
    Eigen::MatrixXd T(2, 6);
    T << Eigen::MatrixXd::Identity(2, 2), s * Eigen::MatrixXd::Identity(2, 2),
        0.5 * s * s * Eigen::MatrixXd::Identity(2, 2);
    const double wgt = (k == 0 || k == N) ? 1 : (k % 2 ? 4 : 2);
    integral += wgt * T.transpose() * Q * T;
  }
  integral *= tau / (3.0 * N);
  EXPECT_LT((Pi - integral).norm(), 1e-10 * Pi.norm());
  // The paper's printed third row is garbled; the right one is [tau^3/6, tau^4/8, tau^5/20] Q.
  EXPECT_NEAR(Pi(4, 0), std::pow(tau, 3) / 6 * Q(0, 0), 1e-14);
  EXPECT_NEAR(Pi(4, 4), std::pow(tau, 5) / 20 * Q(0, 0), 1e-14);
}

TEST(NmpcGeneralLaw, ControlHorizonDefaultsToThePredictionTime) {
  // tau_u is declared with a computed default (tau_r), not a placeholder number.
  auto u_of = [](const nlohmann::json& params) {
    auto b = registry().create("nmpc_general_law", params);
    BlockHarness h(*b);
    h.set_input("q", Eigen::Vector2d(0.3, -0.2));
    h.set_input("qd", Eigen::Vector2d(0.5, 1.0));
    h.set_input("yr", Eigen::Vector2d(0.31, -0.25));
    h.set_input("yrd", Eigen::Vector2d(0.4, 1.1));
    h.set_input("yrdd", Eigen::Vector2d(-1.0, 2.0));
    return Eigen::VectorXd(h.output("u"));
  };
  const Eigen::VectorXd by_default = u_of({{"R", 1e-4}, {"tau_r", 0.02}});
  EXPECT_EQ(by_default, u_of({{"R", 1e-4}, {"tau_r", 0.02}, {"tau_u", 0.02}}));
  EXPECT_GT((by_default - u_of({{"R", 1e-4}, {"tau_r", 0.02}, {"tau_u", 1e-3}})).norm(), 1e-6 * by_default.norm());
  const ParamSpec* tau_u = nullptr;
  for (const auto& p : registry().find("nmpc_general_law")->params)
    if (p.name == "tau_u") tau_u = &p;
  ASSERT_NE(tau_u, nullptr);
  EXPECT_FALSE(tau_u->required());
  EXPECT_EQ(tau_u->describe_default(), "tau_r");
}

TEST(NmpcGeneralLaw, WithoutControlWeightItIsLaw30) {
  auto general = registry().create("nmpc_general_law", {{"Q", 3.0}, {"R", 0.0}, {"tau_r", 0.01}});
  auto law30 = registry().create("nmpc_law", {{"tau_r", 0.01}});
  BlockHarness g(*general), l(*law30);
  const Eigen::Vector2d q(0.3, -0.2), qd(0.5, 1.0), yr(0.31, -0.25), yrd(0.4, 1.1), yrdd(-1.0, 2.0);
  for (BlockHarness* h : {&g, &l}) {
    h->set_input("q", q);
    h->set_input("qd", qd);
    h->set_input("yr", yr);
    h->set_input("yrd", yrd);
    h->set_input("yrdd", yrdd);
  }
  const Eigen::VectorXd ug = g.output("u"), ul = l.output("u");
  EXPECT_LT((ug - ul).norm(), 1e-8 * ul.norm()) << ug.transpose() << " vs " << ul.transpose();
}

TEST(NmpcGeneralLaw, ControlWeightShrinksTheTorque) {
  auto soft = registry().create("nmpc_general_law", {{"R", 1e-13}, {"tau_r", 0.01}, {"tau_u", 0.01}});
  auto hard = registry().create("nmpc_general_law", {{"R", 0.0}, {"tau_r", 0.01}});
  BlockHarness s(*soft), h(*hard);
  for (BlockHarness* b : {&s, &h}) {
    b->set_input("q", Eigen::Vector2d(0.1, 0.1));
    b->set_input("yr", Eigen::Vector2d(0.2, 0.0));
  }
  // Remove gravity's share to compare the feedback parts only.
  auto zero = registry().create("nmpc_general_law", {{"R", 0.0}, {"tau_r", 0.01}});
  BlockHarness z(*zero);
  z.set_input("q", Eigen::Vector2d(0.1, 0.1));
  z.set_input("yr", Eigen::Vector2d(0.1, 0.1));
  const Eigen::VectorXd g = z.output("u");
  EXPECT_LT((s.output("u") - g).norm(), (h.output("u") - g).norm());
}

TEST(NmpcGeneralLaw, RejectsAnIndefiniteWeight) {
  expect_input_error(
      [] {
        registry().create("nmpc_general_law", {{"Q", {{1.0, 0.0}, {0.0, -1.0}}}});
      },
      {"Q", "positive semi-definite"});
}

}  // namespace
}  // namespace blocksim::testing
