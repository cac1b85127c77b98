// The arm model and plant: structure of D and C, and conservation of energy.
#include "blocks/arm/model/two_link_model.hpp"
#include "blocks/arm/two_link_arm.hpp"
#include "tests/test_support.hpp"

#include <Eigen/Eigenvalues>
#include <cstring>
#include <random>

namespace blocksim::testing {
namespace {

using model::TwoLinkModel;
using model::TwoLinkParams;

TEST(TwoLinkModel, InertiaIsSymmetricPositiveDefinite) {
  const TwoLinkModel m{TwoLinkParams{}};
  Eigen::MatrixXd D(2, 2);
  for (double q2 = -3.1; q2 <= 3.1; q2 += 0.1) {
    m.inertia(Eigen::Vector2d(0.3, q2), D);
    EXPECT_DOUBLE_EQ(D(0, 1), D(1, 0));
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(D);
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0) << "q2 = " << q2;
  }
}

TEST(TwoLinkModel, InertiaAndBiasTogetherAreTheSameBitsAsApart) {
  // The blocks ask for D and h at once (one sincos of q2); the separate calls are what
  // the tests, the URDF comparison and the Jacobians use. Both must agree to the bit.
  const TwoLinkModel m{TwoLinkParams{}};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector2d q(u(rng), u(rng)), qd(u(rng), u(rng));
    Eigen::MatrixXd D1(2, 2), D2(2, 2);
    Eigen::VectorXd h1(2), h2(2);
    m.inertia(q, D1);
    m.bias(q, qd, h1);
    m.inertia_and_bias(q, qd, D2, h2);
    ASSERT_TRUE((D1.array() == D2.array()).all()) << "q = " << q.transpose();
    ASSERT_TRUE((h1.array() == h2.array()).all()) << "q = " << q.transpose() << ", qd = " << qd.transpose();
  }
}

TEST(TwoLinkModel, AMemoGivesWhatTheModelGivesAndOnlyRepeatsAreCopies) {
  // model::inertia_and_bias with a memo (what the observer and the law share): each call
  // gives the model's own D and h to the bit; only a call at the q and qd of the last one
  // is a copy. q alike with qd changed (and the reverse) must be computed again.
  const TwoLinkModel m{TwoLinkParams{}};
  model::ArmWorkspace ws(m), fresh(m);
  model::ArmEvalMemo memo(2);
  ws.memo = &memo;
  const Eigen::Vector2d q1(0.3, -1.1), q2(0.3, -1.2), qd1(0.5, 2.0), qd2(0.5, 2.5);
  const std::pair<Eigen::Vector2d, Eigen::Vector2d> calls[] = {{q1, qd1}, {q1, qd1}, {q1, qd2}, {q2, qd2},
                                                               {q2, qd2}, {q1, qd2}, {q1, qd1}};
  const long expected_hits[] = {0, 1, 1, 1, 2, 2, 2};
  for (std::size_t i = 0; i < std::size(calls); ++i) {
    const auto& [q, qd] = calls[i];
    model::inertia_and_bias(m, q, qd, ws);
    model::inertia_and_bias(m, q, qd, fresh);
    EXPECT_TRUE((ws.D.array() == fresh.D.array()).all()) << "call " << i;
    EXPECT_TRUE((ws.h.array() == fresh.h.array()).all()) << "call " << i;
    EXPECT_EQ(memo.hits, expected_hits[i]) << "call " << i;
  }
}

TEST(TwoLinkModel, TheObserverAndTheLawShareTheirModelAndTheRunIsTheSame) {
  // In figure 5 the observer and the NMPC law evaluate the nominal model at the estimate:
  // one memo serves both. The same diagram with the law's model written out (an equal
  // model under another key: nothing shared) runs to the same bits, with the assembled
  // Jacobian and with CVODE's differences (which perturb q and qd one at a time).
  const std::string file = std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_nmpc_estimator49.json";
  LoadedDiagram shared = load_diagram(file, registry());
  LoadOptions o;
  o.set.push_back({"controller/law.model", {{"type", "two_link"}, {"m1", 10.0}}});  // m1 as by default
  LoadedDiagram separate = load_diagram(file, registry(), o);
  RunContext a(*shared.diagram), b(*separate.diagram);
  EXPECT_EQ(a.scratch_objects() + 1, b.scratch_objects());
  for (const char* jac : {"analytic", "dq"}) {
    SimulationSettings s = shared.spec.simulation;
    s.output_interval = 1e-2;
    s.solver.jacobian = jac;
    const SimulationResult ra = simulate(*shared.diagram, s), rb = simulate(*separate.diagram, s);
    ASSERT_TRUE(ra.complete && rb.complete) << ra.failure << rb.failure;
    ASSERT_EQ(ra.values.size(), rb.values.size()) << jac;
    EXPECT_EQ(std::memcmp(ra.values.data(), rb.values.data(), sizeof(double) * ra.values.size()), 0) << jac;
    EXPECT_EQ(ra.stats.steps, rb.stats.steps) << jac;
  }
}

TEST(TwoLinkModel, DdotMinusTwoCIsSkewSymmetric) {
  // Along a trajectory: dD/dt = dD/dq qd by central differences; N = Ddot - 2C must be
  // skew-symmetric (the passivity property the paper's Lyapunov arguments lean on).
  const TwoLinkModel m{TwoLinkParams{}};
  Eigen::MatrixXd Dp(2, 2), Dm(2, 2), C(2, 2);
  double largest = 0;
  for (double t = 0; t < 3; t += 0.37) {
    const Eigen::Vector2d q(std::sin(t), 0.5 * std::cos(2 * t));
    const Eigen::Vector2d qd(std::cos(t), -std::sin(2 * t));
    const double h = 1e-6;
    m.inertia(q + h * qd, Dp);
    m.inertia(q - h * qd, Dm);
    const Eigen::MatrixXd Ddot = (Dp - Dm) / (2 * h);
    m.coriolis(q, qd, C);
    const Eigen::MatrixXd N = Ddot - 2 * C;
    EXPECT_LT((N + N.transpose()).norm(), 1e-7) << "t = " << t;
    largest = std::max(largest, N.norm());
  }
  EXPECT_GT(largest, 0.5) << "N is not trivially zero";
}

double energy(const TwoLinkParams& p, const Eigen::Vector4d& x) {
  const TwoLinkModel m{p};
  Eigen::MatrixXd D(2, 2);
  m.inertia(x.head<2>(), D);
  const Eigen::Vector2d qd = x.tail<2>();
  // G = dV/dq with V = (m1 lc1 + m2 l1) g sin q1 + m2 lc2 g sin(q1 + q2).
  const double V = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g * std::sin(x[0]) + p.m2 * p.lc2 * p.g * std::sin(x[0] + x[1]);
  return 0.5 * qd.dot(D * qd) + V;
}

void expect_energy_conserved(double g) {
  nlohmann::json d = {{"name", "free_arm"},
                      {"blocks",
                       {{{"name", "zero"}, {"type", "constant"}, {"params", {{"value", {0.0, 0.0}}}}},
                        {{"name", "arm"},
                         {"type", "two_link_arm"},
                         {"params", {{"g", g}, {"q0", {0.3, -0.4}}, {"qd0", {2.0, -1.5}}}}}}},
                      {"connections", {{{"from", "zero.y"}, {"to", "arm.u"}}}},
                      {"simulation", {{"t_final", 3.0}, {"rtol", 1e-11}, {"atol", 1e-12}, {"output_interval", 0.01}}},
                      {"log", {"arm.x"}}};
  auto r = run_json(d);
  ASSERT_TRUE(r.complete) << r.failure;
  TwoLinkParams p;
  p.g = g;
  auto state = [&](std::size_t i) { return Eigen::Vector4d(r.at(i, 0), r.at(i, 1), r.at(i, 2), r.at(i, 3)); };
  const double E0 = energy(p, state(0));
  double drift = 0, motion = 0;
  for (std::size_t i = 1; i < r.rows(); ++i) {
    drift = std::max(drift, std::abs(energy(p, state(i)) - E0));
    motion = std::max(motion, std::abs(r.at(i, 1) - r.at(0, 1)));
  }
  EXPECT_LT(drift, 1e-7 * std::max(1.0, std::abs(E0))) << "g = " << g;
  EXPECT_GT(motion, 0.5) << "the arm actually moved";
}

TEST(TwoLinkArm, ConservesKineticEnergyWithoutGravity) { expect_energy_conserved(0.0); }
TEST(TwoLinkArm, ConservesTotalEnergyWithGravity) { expect_energy_conserved(9.81); }

TEST(TwoLinkArm, ForwardDynamicsInvertsTheEquationOfMotion) {
  // qdd from the block, put back into D qdd + C qd + G + Fr = u + b.
  auto blk = registry().create("two_link_arm", {{"Fc", 5.0}, {"Fv", 2.0}});
  BlockHarness h(*blk);
  const Eigen::Vector4d x(0.2, -0.7, 1.1, -0.4);
  const Eigen::Vector2d u(30.0, -12.0), b(1.0, 2.0);
  h.set_state(x);
  h.set_input("u", u);
  h.set_input("b", b);
  EXPECT_TRUE(h.settle_modes());  // both joints move: sliding with their velocities
  EXPECT_EQ(h.modes(), Eigen::VectorXi(Eigen::Vector2i(1, -1)));
  const Eigen::VectorXd xd = h.derivatives();
  const TwoLinkModel m{TwoLinkParams{}};
  Eigen::MatrixXd D(2, 2), C(2, 2);
  Eigen::VectorXd G(2);
  m.inertia(x.head<2>(), D);
  m.coriolis(x.head<2>(), x.tail<2>(), C);
  m.gravity(x.head<2>(), G);
  const Eigen::Vector2d Fr = 5.0 * x.tail<2>().cwiseSign() + 2.0 * x.tail<2>();
  EXPECT_LT((D * xd.tail<2>() + C * x.tail<2>() + G + Fr - u - b).norm(), 1e-10);
  EXPECT_LT((xd.head<2>() - x.tail<2>()).norm(), 1e-15);
}

TEST(TwoLinkArm, TheFixedSizeRightHandSideIsTheGeneralPathsBits) {
  // Without stick-slip modes and without the tanh law, the block computes its accelerations
  // on fixed-size storage (RigidArm::free_accelerations2). It must give, to the bit, what
  // the general path gives: the model through its RigidArmModel interface, r = u + b - h,
  // then StickSlip::accelerations with no modes.
  struct Case {
    nlohmann::json params;
    double fc, fv;
  };
  const Case cases[] = {{nlohmann::json::object(), 0.0, 0.0},
                        {{{"friction", "sign"}, {"Fc", 5.0}, {"Fv", 2.0}}, 5.0, 2.0},
                        {{{"Fv", 1.5}}, 0.0, 1.5}};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> r(-4.0, 4.0);
  for (const Case& c : cases) {
    auto blk = registry().create("two_link_arm", c.params);
    ASSERT_EQ(blk->num_modes(), 0) << c.params.dump();
    BlockHarness h(*blk);
    const TwoLinkModel tl{TwoLinkParams{}};
    const model::RigidArmModel& m = tl;
    const model::StickSlip friction(Eigen::Vector2d::Constant(c.fc), Eigen::Vector2d::Constant(c.fv));
    model::StickSlip::Workspace fw(2);
    for (int k = 0; k < 200; ++k) {
      Eigen::Vector4d x(r(rng), r(rng), r(rng), r(rng));
      if (k % 10 == 0) x[2] = 0.0;  // sign(0) = 0
      const Eigen::Vector2d u(50 * r(rng), 50 * r(rng)), b(r(rng), r(rng));
      h.set_state(x);
      h.set_input("u", u);
      h.set_input("b", b);
      const Eigen::VectorXd xd = h.derivatives();
      Eigen::MatrixXd D(2, 2);
      Eigen::VectorXd hq(2), qdd(2), f(2);
      m.inertia_and_bias(x.head<2>(), x.tail<2>(), D, hq);
      const Eigen::Vector2d tau = u + b;
      const Eigen::VectorXd rr = tau - hq;
      friction.accelerations(D, rr, x.tail<2>(), nullptr, qdd, f, fw);
      ASSERT_EQ(std::memcmp(xd.data() + 2, qdd.data(), 2 * sizeof(double)), 0)
          << c.params.dump() << " at x = " << x.transpose() << ": " << xd.tail<2>().transpose() << " against "
          << qdd.transpose();
      ASSERT_EQ(std::memcmp(xd.data(), x.data() + 2, 2 * sizeof(double)), 0);
    }
  }
}

TEST(TwoLinkArm, IsRigidArmWithTheTwoLinkModelToTheBit) {
  // two_link_arm is rigid_arm with the paper's model and its parameters at the top level:
  // for the same parameters (moved into "model"), every derivative is the same to the bit,
  // and so is a whole run with stick-slip events (figure 7's plant: Fc = Fv = 5).
  const nlohmann::json cases[] = {nlohmann::json::object(),
                                  {{"friction", "sign"}, {"Fc", 5.0}, {"Fv", 2.0}, {"m2", 6.5}},
                                  {{"friction", "tanh"}, {"Fc", {1.0, 2.0}}, {"v_eps", 0.01}, {"lc2", 0.625}},
                                  {{"Fc", 5.0}, {"Fv", 5.0}, {"I2", 0.5}, {"g", 3.0}, {"qd0", {0.5, -0.5}}}};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> r(-4.0, 4.0);
  for (const nlohmann::json& c : cases) {
    nlohmann::json rigid = c, model = {{"type", "two_link"}};
    for (const char* k : {"m1", "l1", "lc1", "I1", "m2", "l2", "lc2", "I2", "g"})
      if (rigid.contains(k)) model[k] = rigid[k], rigid.erase(k);
    rigid["model"] = model;
    auto a = registry().create("two_link_arm", c);
    auto b = registry().create("rigid_arm", rigid);
    ASSERT_EQ(a->num_modes(), b->num_modes()) << c.dump();
    ASSERT_EQ(a->num_zero_crossings(), b->num_zero_crossings()) << c.dump();
    BlockHarness ha(*a), hb(*b);
    for (int k = 0; k < 200; ++k) {
      Eigen::Vector4d x(r(rng), r(rng), r(rng), r(rng));
      if (k % 10 == 0) x[2] = 0.0;  // sign(0) = 0
      const Eigen::Vector2d u(50 * r(rng), 50 * r(rng)), d(r(rng), r(rng));
      for (BlockHarness* h : {&ha, &hb}) {
        h->set_state(x);
        h->set_input("u", u);
        h->set_input("b", d);
      }
      const Eigen::VectorXd xa = ha.derivatives(), xb = hb.derivatives();
      ASSERT_EQ(std::memcmp(xa.data(), xb.data(), 4 * sizeof(double)), 0)
          << c.dump() << " at x = " << x.transpose() << ": " << xa.transpose() << " against " << xb.transpose();
    }
  }
  nlohmann::json d = read_json("diagrams/fig7_mismatch_estimator49.json");
  const SimulationResult ra = run_json(d);
  for (auto& blk : d["blocks"])
    if (blk.value("type", "") == "two_link_arm") {
      nlohmann::json model = {{"type", "two_link"}};
      for (const char* k : {"m2", "lc2", "I2"}) model[k] = blk["params"][k], blk["params"].erase(k);
      blk["type"] = "rigid_arm";
      blk["params"]["model"] = model;
    }
  const SimulationResult rb = run_json(d);
  ASSERT_TRUE(ra.complete && rb.complete) << ra.failure << rb.failure;
  ASSERT_GT(ra.state_events, 0);
  ASSERT_EQ(ra.state_events, rb.state_events);
  ASSERT_EQ(ra.values.size(), rb.values.size());
  ASSERT_EQ(ra.times, rb.times);
  EXPECT_EQ(std::memcmp(ra.values.data(), rb.values.data(), ra.values.size() * sizeof(double)), 0);
}

}  // namespace
}  // namespace blocksim::testing
