// The NMPC law (30): gains from tau_r (eq. 29-30) and the closed-loop error dynamics.
#include "blocks/arm/model/two_link_model.hpp"
#include "blocks/arm/computed_torque_law.hpp"
#include "tests/test_support.hpp"

#include <cstring>
#include <random>

namespace blocksim::testing {
namespace {

TEST(NmpcLaw, GainsFromPredictionTimeMatchEq30) {
  for (double tau : {1e-3, 0.02, 0.5}) {
    auto blk = registry().create("nmpc_law", {{"tau_r", tau}});
    const auto& law = dynamic_cast<const blocks::NmpcLaw&>(*blk);
    // eq. 29: [Pi3^-1 Pi2^T] with Pi2^T = [tau^3/6, tau^4/8], Pi3 = tau^5/20.
    EXPECT_NEAR(law.K1()[0], (std::pow(tau, 3) / 6) / (std::pow(tau, 5) / 20), 1e-9 * law.K1()[0]);
    EXPECT_NEAR(law.K2()[1], (std::pow(tau, 4) / 8) / (std::pow(tau, 5) / 20), 1e-9 * law.K2()[1]);
    EXPECT_NEAR(law.K1()[0], 10.0 / (3.0 * tau * tau), 1e-9 * law.K1()[0]);
    EXPECT_NEAR(law.K2()[0], 5.0 / (2.0 * tau), 1e-12 * law.K2()[0]);
  }
}

TEST(NmpcLaw, TheTwoLinkLawIsTheGeneralPathsBits) {
  // For a two-link model computed_torque writes the law out on two elements. It must be, to
  // the bit, the general path's: u = D0 v + (h0 - eta), v = yrdd - K2 (qd - yrd) - K1 (q - yr),
  // in dynamic-size storage with the model through its RigidArmModel interface.
  auto blk = registry().create("nmpc_law", {{"tau_r", 1e-3}});
  const auto& law = dynamic_cast<const blocks::NmpcLaw&>(*blk);
  BlockHarness hb(*blk);
  const model::TwoLinkModel tl{model::TwoLinkParams{}};
  const model::RigidArmModel& m = tl;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> r(-4.0, 4.0);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector2d q(r(rng), r(rng)), qd(r(rng), r(rng)), yr(r(rng), r(rng)), yrd(r(rng), r(rng)),
        yrdd(r(rng), r(rng)), eta(r(rng), r(rng));
    hb.set_input("q", q);
    hb.set_input("qd", qd);
    hb.set_input("yr", yr);
    hb.set_input("yrd", yrd);
    hb.set_input("yrdd", yrdd);
    hb.set_input("eta", eta);
    const Eigen::VectorXd u = hb.output("u");
    Eigen::MatrixXd D(2, 2);
    Eigen::VectorXd h(2), v(2), expected(2);
    m.inertia_and_bias(q, qd, D, h);
    v = yrdd - law.K2().cwiseProduct(qd - yrd) - law.K1().cwiseProduct(q - yr);
    expected = D.lazyProduct(v);
    expected += h - eta;
    ASSERT_EQ(std::memcmp(u.data(), expected.data(), 2 * sizeof(double)), 0)
        << "at q = " << q.transpose() << ": " << u.transpose() << " against " << expected.transpose();
  }
}

// e(t) of e'' + K2 e' + K1 e = 0 with e(0) = e0, e'(0) = 0 (under-damped).
double error_underdamped(double K1, double K2, double e0, double t) {
  const double s = K2 / 2, w = std::sqrt(K1 - s * s);
  return e0 * std::exp(-s * t) * (std::cos(w * t) + s / w * std::sin(w * t));
}

TEST(NmpcLaw, FullStateExactModelGivesTheLinearErrorDynamics) {
  // The plant starts off the reference; with the exact model and measured states, the
  // error obeys e'' + K2 e' + K1 e = 0 (eq. 17 with the gains of eq. 30).
  nlohmann::json d = read_json("diagrams/fig2_nmpc_no_compensation.json");
  rewire(d, "law.q", "plant.y");
  rewire(d, "law.qd", "plant.qd");
  for (auto& b : d["blocks"]) {
    if (b["name"] == "plant") b["params"]["q0"] = {0.01, -0.02};
    if (b["name"] == "saturation") b["params"]["upper"] = 1e9, b["params"]["lower"] = -1e9;
    if (b["name"] == "disturbance") b["params"]["values"] = {{0.0, 0.0}, {0.0, 0.0}};
  }
  d["simulation"]["t_final"] = 0.01;
  d["simulation"]["rtol"] = 1e-10;
  d["simulation"]["atol"] = 1e-13;
  d["simulation"]["output_interval"] = 1e-5;
  auto r = run_json(d);
  ASSERT_TRUE(r.complete) << r.failure;
  const double K1 = 10.0 / 3.0 * 1e6, K2 = 2500.0;
  double worst = 0;
  for (std::size_t i = 0; i < r.rows(); ++i) {
    const double t = r.times[i];
    worst = std::max(worst, std::abs(value_at(r, "tracking_error.y[0]", t) - error_underdamped(K1, K2, 0.01, t)));
    worst = std::max(worst, std::abs(value_at(r, "tracking_error.y[1]", t) - error_underdamped(K1, K2, -0.02, t)));
  }
  EXPECT_LT(worst, 1e-8);
  EXPECT_GT(std::abs(value_at(r, "tracking_error.y[0]", 0.001)), 1e-4) << "the error is still visible at 1 ms";
}

}  // namespace
}  // namespace blocksim::testing
