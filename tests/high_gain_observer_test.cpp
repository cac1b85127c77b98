// The high-gain observer alone, fed by the plant's y and u: it converges at the rate the
// roots of s^2 + h1 s + h2 predict.
#include "blocks/arm/high_gain_observer.hpp"
#include "blocks/arm/model/two_link_model.hpp"
#include "tests/test_support.hpp"

#include <cstring>
#include <random>

namespace blocksim::testing {
namespace {

TEST(HighGainObserver, GainsFromGammaAndEpsFollowEq56) {
  auto blk = registry().create("high_gain_observer", {{"gamma1", 2.0}, {"gamma2", 1.0}, {"eps", 0.01}});
  const auto& obs = dynamic_cast<const blocks::HighGainObserver&>(*blk);
  EXPECT_DOUBLE_EQ(obs.h1(), 200.0);
  EXPECT_DOUBLE_EQ(obs.h2(), 10000.0);
  try {
    registry().create("high_gain_observer", {{"h1", 5.0}, {"gamma1", 2.0}, {"gamma2", 1.0}, {"eps", 0.1}});
    ADD_FAILURE() << "h1 together with gamma1, gamma2, eps was accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("give either h1, h2 or gamma1, gamma2, eps, not both"));
  }
}

TEST(HighGainObserver, TheTwoLinkRightHandSideIsTheGeneralPathsBits) {
  // For a two-link model the observer's derivatives are written out on two elements. They
  // must be, to the bit, the general path's: the model through its RigidArmModel interface,
  // qdd = D0^-1 (u + eta - h0) in dynamic-size storage, then the gains.
  auto blk = registry().create("high_gain_observer", {{"h1", 1e4}, {"h2", 1e8}});
  BlockHarness hb(*blk);
  const model::TwoLinkModel tl{model::TwoLinkParams{}};
  const model::RigidArmModel& m = tl;
  Eigen::LLT<Eigen::MatrixXd> llt(2);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> r(-4.0, 4.0);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector4d x(r(rng), r(rng), r(rng), r(rng));
    const Eigen::Vector2d y(x[0] + 1e-3 * r(rng), x[1] + 1e-3 * r(rng));
    const Eigen::Vector2d u(100 * r(rng), 100 * r(rng)), eta(5 * r(rng), 5 * r(rng));
    hb.set_state(x);
    hb.set_input("y", y);
    hb.set_input("u", u);
    hb.set_input("eta", eta);
    const Eigen::VectorXd xd = hb.derivatives();
    Eigen::MatrixXd D(2, 2);
    Eigen::VectorXd h(2), tau(2), expected(4);
    m.inertia_and_bias(x.head<2>(), x.tail<2>(), D, h);
    tau = u + eta;
    Eigen::VectorXd qdd = tau - h;
    model::solve_spd(D, llt, qdd);
    const Eigen::VectorXd e = y - x.head<2>();
    expected.tail(2) = qdd;
    expected.tail(2) += 1e8 * e;
    expected.head(2) = x.tail<2>() + 1e4 * e;
    ASSERT_EQ(std::memcmp(xd.data(), expected.data(), 4 * sizeof(double)), 0)
        << "at x = " << x.transpose() << ": " << xd.transpose() << " against " << expected.transpose();
  }
}

TEST(HighGainObserver, ConvergesAtThePredictedRate) {
  // Plant driven by a smooth torque; observer starts 0.01 rad off in position.
  nlohmann::json d = {{"name", "observer_alone"},
                      {"blocks",
                       {{{"name", "torque"},
                         {"type", "sine"},
                         {"params", {{"amplitude", {80.0, 20.0}}, {"omega", 3.0}, {"bias", {120.0, 25.0}}}}},
                        {{"name", "plant"}, {"type", "two_link_arm"}},
                        {{"name", "observer"},
                         {"type", "high_gain_observer"},
                         {"params", {{"h1", 1e4}, {"h2", 1e8}, {"x_hat0", {0.01, -0.01, 0.0, 0.0}}}}},
                        {{"name", "err"}, {"type", "sum"}, {"params", {{"signs", "+-"}, {"size", 4}}}}}},
                      {"connections",
                       {{{"from", "torque.y"}, {"to", {"plant.u", "observer.u"}}},
                        {{"from", "plant.y"}, {"to", "observer.y"}},
                        {{"from", "plant.x"}, {"to", "err.u1"}},
                        {{"from", "observer.xh"}, {"to", "err.u2"}}}},
                      {"simulation", {{"t_final", 0.01}, {"rtol", 1e-10}, {"atol", 1e-14}, {"output_interval", 1e-5}}},
                      {"log", {"err.y"}}};
  auto r = run_json(d);
  ASSERT_TRUE(r.complete) << r.failure;
  // Linear error dynamics of e = q - xh1: e'' + h1 e' + h2 e = 0 with e(0) = e0 and
  // e'(0) = (qd - xh2) - h1 e0 = -h1 e0; roots -5000 +- 8660i. So
  // e(t) = e0 exp(-5000 t) (cos(w t) - (5000 / w) sin(w t)), w = 8660.
  const double s = 5000.0, w = std::sqrt(1e8 - s * s);
  auto linear = [&](double e0, double t) {
    return e0 * std::exp(-s * t) * (std::cos(w * t) - s / w * std::sin(w * t));
  };
  // The error dynamics are linear up to the difference between the plant's acceleration at
  // (q, qd) and the nominal model's at (xh1, xh2): O(|e|) against h2 e, a part in 1e5 here
  // (measured: at most 8e-8 rad of the 0.01 rad error). 1e-6 rad is 1e-4 of e0; a gain off
  // by 1 % (h2 = 1.01e8) moves e(t) by 8.6e-6 to 2.2e-5.
  for (double t : {5e-5, 1e-4, 2e-4, 4e-4, 6e-4}) {
    EXPECT_NEAR(value_at(r, "err.y[0]", t), linear(-0.01, t), 1e-6) << "t = " << t;
    EXPECT_NEAR(value_at(r, "err.y[1]", t), linear(0.01, t), 1e-6) << "t = " << t;
  }
  // After 2 ms the envelope 0.01 e^{-5000 t} (1.16) is 5e-7: the error is below that.
  for (std::size_t i = 0; i < r.rows(); ++i) {
    if (r.times[i] < 2e-3) continue;
    EXPECT_LT(std::abs(r.at(i, 0)), 1e-6) << r.times[i];
    EXPECT_LT(std::abs(r.at(i, 2)), 1e-2) << r.times[i];
  }
}

}  // namespace
}  // namespace blocksim::testing
