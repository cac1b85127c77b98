// Rows interpolated away from the integrator (framework/solve/dense_output.hpp): a copy of a CVODE
// step's Nordsieck array, evaluated with nordsieck_value, gives CVodeGetDky's values to the
// bit, at every order the methods take; and a run logging through the writer thread (which
// interpolates its rows so) stops at a diverging state as a run evaluating inline does.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "blocks/standard_blocks.hpp"
#include "framework/solve/dense_output.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/integrator.hpp"
#include "tests/writer_support.hpp"
#include "framework/solve/writer_thread.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {
namespace {

// Van der Pol (mu = 5) and a decaying, rotating pair: smooth, with steps of every order.
class TwoSystems final : public OdeSystem {
 public:
  int size() const override { return 4; }
  int rhs(double, const double* x, double* xd) override {
    const double mu = 5.0;
    xd[0] = x[1];
    xd[1] = mu * (1 - x[0] * x[0]) * x[1] - x[0];
    xd[2] = -0.1 * x[2] - 3.0 * x[3];
    xd[3] = 3.0 * x[2] - 0.1 * x[3];
    return 0;
  }
  const std::string& last_fault() const override { return fault_; }

 private:
  std::string fault_;
};

struct Compared {
  long rows = 0, steps = 0;
  std::set<int> orders;
};

// Rows (several per step), each interpolated both ways: geometrically spaced over the
// first, short steps of low order, then every `dt`.
Compared compare_with_get_dky(const std::string& method, double dt) {
  TwoSystems sys;
  SolverSettings s;
  s.method = method;
  s.rtol = 1e-9;
  s.atol = 1e-11;
  s.max_steps = 1000000;
  auto integ = make_cvode_integrator(s, sys);
  EXPECT_TRUE(integ->has_nordsieck());
  Eigen::VectorXd x(4), y(4);
  x << 2.0, 0.0, 1.0, 0.0;
  const double tf = 10.0;
  integ->start(0.0, x, tf);
  Compared c;
  long serial = -1;
  std::vector<double> times;
  for (double t = 1e-9; t < dt; t *= 1.2) times.push_back(t);
  for (long k = 1; k * dt < tf; ++k) times.push_back(k * dt);
  for (const double t : times) {
    EXPECT_FALSE(integ->step_past(t, x).root);
    const NordsieckStep& p = integ->nordsieck();
    EXPECT_LE(std::abs(p.s(t)), 1.0) << "t = " << t << " is not in the step ending at " << p.tn;
    if (p.serial != serial) ++c.steps, serial = p.serial;
    c.orders.insert(p.q);
    nordsieck_value(p, t, y.data());
    integ->advance(t, x);  // CVodeGetDky
    EXPECT_EQ(std::memcmp(x.data(), y.data(), sizeof(double) * 4), 0)
        << method << " at t = " << t << " (order " << p.q << "): " << x.transpose() << " against " << y.transpose();
    ++c.rows;
    if (::testing::Test::HasFailure()) break;
  }
  return c;
}

TEST(DenseOutput, TheCopiedPolynomialGivesCvodesValuesToTheBitAtEveryBdfOrder) {
  const Compared c = compare_with_get_dky("bdf", 1e-3);
  EXPECT_GT(c.rows, c.steps) << "rows per step: the test needs several";
  for (int q = 1; q <= 5; ++q) EXPECT_TRUE(c.orders.count(q)) << "BDF order " << q << " not taken";
}

TEST(DenseOutput, TheCopiedPolynomialGivesCvodesValuesToTheBitAtAdamsOrders) {
  const Compared c = compare_with_get_dky("adams", 1e-3);
  EXPECT_GT(c.rows, c.steps);
  EXPECT_TRUE(c.orders.count(1));
  EXPECT_GE(*c.orders.rbegin(), 7) << "Adams' high orders (more vectors than BDF's) not taken";
}

TEST(DenseOutput, ABoundedPolynomialBoundsEveryValueInItsStep) {
  // sum_j |zn[j]| bounds |y(t)| for |s| <= 1; the test refuses a limit below it, a NaN
  // and an infinity, and takes one just above it.
  const double z0[2] = {1.0, -2.0}, z1[2] = {0.5, 0.25}, z2[2] = {-0.25, 0.5};
  NordsieckStep p;
  p.tn = 1.0, p.h = 0.1, p.q = 2, p.n = 2;
  p.zn[0] = z0, p.zn[1] = z1, p.zn[2] = z2;
  EXPECT_TRUE(p.bounded_by(2.76));
  EXPECT_FALSE(p.bounded_by(2.75));  // element 1: 2 + 0.25 + 0.5
  double y[2];
  nordsieck_value(p, 0.9, y);  // s = -1: z0 - z1 + z2
  EXPECT_DOUBLE_EQ(y[1], -2.0 - 0.25 + 0.5);
  const double nan[2] = {std::nan(""), 0.0}, inf[2] = {INFINITY, 0.0};
  p.zn[1] = nan;
  EXPECT_FALSE(p.bounded_by(1e300));
  p.zn[1] = inf;
  EXPECT_FALSE(p.bounded_by(INFINITY));
}

TEST(DenseOutput, AStateBlockEvaluatesRowsInTheirStepsAndRefusesAStepItHasNoRoomFor) {
  // A block of 4 rows of 2 states has room for 4 steps and 4 * 4 * 2 = 32 values of them:
  // three steps of order 4 (10 values each), not four; four of order 1, not five. Rows
  // hold their step's value at their time.
  StateBlock b(2, 1, 4);
  const int modes[1] = {0};
  const double x[2] = {7.0, 8.0};
  double z[5][2] = {{1.0, 2.0}, {0.5, -0.5}, {0.125, 0.25}, {1.0, 0.0}, {0.0, 1.0}};
  NordsieckStep p;
  p.h = 0.5, p.q = 4, p.n = 2;
  for (int j = 0; j <= 4; ++j) p.zn[j] = z[j];
  for (int k = 0; k < 3; ++k) {
    p.serial = k, p.tn = 1.0 + k;
    z[0][0] = k;  // each step its own values
    ASSERT_TRUE(b.add_step(p)) << "step " << k;
    EXPECT_EQ(b.last_step_serial(), k);
  }
  p.serial = 3;
  EXPECT_FALSE(b.add_step(p)) << "40 values in an arena of 32";
  EXPECT_EQ(b.last_step_serial(), 2);
  b.append(2.5, -1, RowKind::before_event, x, modes, 9.0);
  b.append_in_step(2.75, 3, RowKind::sample, modes, 9.0);  // in the last step: tn = 3
  double scratch[2], expect[2];
  EXPECT_EQ(b.state(0, scratch), b.x(0));
  const double* v = b.state(1, scratch);
  p.tn = 3.0;
  z[0][0] = 2;
  nordsieck_value(p, 2.75, expect);
  EXPECT_EQ(v[0], expect[0]);
  EXPECT_EQ(v[1], expect[1]);
  EXPECT_EQ(v[0], 2.0 - 0.5 * 0.5 + 0.125 * 0.25 - 0.125);  // s = -0.5
  b.clear();
  EXPECT_EQ(b.last_step_serial(), -1);
  p.q = 1;
  for (int k = 0; k < 4; ++k) EXPECT_TRUE(b.add_step(p)) << "step " << k;
  EXPECT_FALSE(b.add_step(p)) << "a fifth step for four rows";
}

TEST(DenseOutput, ADivergingRunThroughTheWriterStopsWhereAnInlineRunStops) {
  // x' = x from 1 passes state_limit = 1e3 at t = ln 1000 = 6.9: the rows the writer would
  // interpolate in that step could be beyond the limit, so the solver's thread interpolates
  // them itself and stops the run there with the same message and the same rows.
  BlockRegistry reg;
  register_standard_blocks(reg);
  const std::string text = R"({"name": "growth",
    "blocks": [{"name": "x", "type": "integrator", "params": {"x0": [1.0]}},
               {"name": "k", "type": "gain", "params": {"k": 1.0}}],
    "connections": [{"from": "x.y", "to": "k.u"}, {"from": "k.y", "to": "x.u"}],
    "log": ["x.y"],
    "simulation": {"t_final": 20, "output_interval": 0.001, "state_limit": 1000}})";
  LoadedDiagram d = load_diagram_text(text, reg);
  const blocksim::testing::InlineAndThreaded r =
      blocksim::testing::run_inline_and_threaded(*d.diagram, d.spec.simulation);
  ASSERT_FALSE(r.inline_run.complete);
  EXPECT_NE(r.inline_run.failure.find("diverges"), std::string::npos) << r.inline_run.failure;
  EXPECT_NE(r.inline_run.failure.find("at t = 6.908"), std::string::npos) << r.inline_run.failure;
  blocksim::testing::expect_same_rows(r);
  EXPECT_GT(r.kept.times.size(), 6900u);
}

}  // namespace
}  // namespace blocksim
