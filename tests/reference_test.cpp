// The reference generator: derivatives against finite differences; the reference of
// docs/paper.md ("Section 7's simulations, made exact").
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

void expect_consistent_derivatives(const Block& b, double t0, double t1) {
  BlockHarness h(b);
  const double dt = 1e-6;
  for (double t = t0; t < t1; t += 0.13) {
    const Eigen::VectorXd fd1 = (h.output("yr", t + dt) - h.output("yr", t - dt)) / (2 * dt);
    const Eigen::VectorXd fd2 = (h.output("yrd", t + dt) - h.output("yrd", t - dt)) / (2 * dt);
    EXPECT_LT((fd1 - h.output("yrd", t)).norm(), 1e-6) << t;
    EXPECT_LT((fd2 - h.output("yrdd", t)).norm(), 1e-5) << t;
  }
}

TEST(Reference, CosineMatchesScenarios) {
  auto b = registry().create("reference", {{"a", {1.0, 0.5}}, {"w", {1.0, 2.0}}});
  BlockHarness h(*b);
  const double t = 1.7;
  EXPECT_NEAR(h.output("yr", t)[0], 1 - std::cos(t), 1e-15);
  EXPECT_NEAR(h.output("yr", t)[1], 0.5 * (1 - std::cos(2 * t)), 1e-15);
  EXPECT_NEAR(h.output("yrd", t)[1], std::sin(2 * t), 1e-15);
  EXPECT_NEAR(h.output("yrdd", t)[1], 2 * std::cos(2 * t), 1e-15);
  expect_consistent_derivatives(*b, 0.1, 5.0);
}

TEST(Reference, QuinticIsRestToRest) {
  auto b = registry().create(
      "reference",
      {{"kind", "quintic"}, {"q_start", {0.0, 1.0}}, {"q_end", {1.0, -1.0}}, {"t_start", 0.5}, {"duration", 2.0}});
  BlockHarness h(*b);
  EXPECT_NEAR(h.output("yr", 0.0)[1], 1.0, 1e-15);
  EXPECT_NEAR(h.output("yr", 2.5)[0], 1.0, 1e-15);
  EXPECT_NEAR(h.output("yr", 1.5)[0], 0.5, 1e-15);  // symmetric profile
  for (double t : {0.5, 2.5}) {
    EXPECT_NEAR(h.output("yrd", t).norm(), 0.0, 1e-15);
    EXPECT_NEAR(h.output("yrdd", t).norm(), 0.0, 1e-12);
  }
  expect_consistent_derivatives(*b, 0.6, 2.4);
  std::vector<double> bps;
  b->time_breakpoints(0, 10, bps);
  EXPECT_EQ(bps, (std::vector<double>{0.5, 2.5}));
}

}  // namespace
}  // namespace blocksim::testing
