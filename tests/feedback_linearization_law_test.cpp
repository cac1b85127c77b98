// Feedback linearization (15)+(16): e'' + K2 e' + K1 e = 0 with chosen gains (eq. 17).
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

TEST(FeedbackLinearizationLaw, ErrorFollowsTheChosenPoles) {
  nlohmann::json d = read_json("diagrams/feedback_linearization.json");
  for (auto& b : d["blocks"]) {
    if (b["name"] == "plant") b["params"]["q0"] = {0.05, -0.03};
    if (b["name"] == "law") b["params"] = {{"K1", 100.0}, {"K2", 20.0}};  // double pole at -10
    if (b["name"] == "disturbance") b["params"]["values"] = {{0.0, 0.0}, {0.0, 0.0}};
  }
  d["simulation"]["t_final"] = 1.0;
  d["simulation"]["rtol"] = 1e-10;
  d["simulation"]["atol"] = 1e-12;
  d["simulation"]["output_interval"] = 1e-3;
  auto r = run_json(d);
  ASSERT_TRUE(r.complete) << r.failure;
  // Critically damped: e = e0 (1 + 10 t) exp(-10 t) when e'(0) = 0.
  double worst = 0;
  for (std::size_t i = 0; i < r.rows(); ++i) {
    const double t = r.times[i];
    const double f = (1 + 10 * t) * std::exp(-10 * t);
    worst = std::max(worst, std::abs(value_at(r, "tracking_error.y[0]", t) - 0.05 * f));
    worst = std::max(worst, std::abs(value_at(r, "tracking_error.y[1]", t) + 0.03 * f));
  }
  EXPECT_LT(worst, 1e-8);
}

TEST(FeedbackLinearizationLaw, SteadyErrorUnderDisturbanceIsDinvBOverK1) {
  // eq. 37 with eta_est = 0: e_ss = D0(q)^-1 b / K1 (quasi-steady while b acts).
  auto r = run_json(read_json("diagrams/feedback_linearization.json"));
  ASSERT_TRUE(r.complete) << r.failure;
  for (double t : {2.0, 3.9}) {
    const Eigen::Vector2d q(value_at(r, "plant.y[0]", t), value_at(r, "plant.y[1]", t));
    const Eigen::Vector2d expected = nominal_dinv(q) * Eigen::Vector2d(10.0, 10.0) / 2500.0;
    for (int i = 0; i < 2; ++i) {
      const double e = value_at(r, "tracking_error.y[" + std::to_string(i) + "]", t);
      EXPECT_NEAR(e, expected[i], 0.05 * std::abs(expected[i])) << "t = " << t << " joint " << i;
    }
  }
}

}  // namespace
}  // namespace blocksim::testing
