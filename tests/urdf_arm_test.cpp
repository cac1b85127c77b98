// Arms read from URDF (blocks/arm/model/urdf_model.hpp) and the rigid_arm plant: the URDF model
// of the paper's arm against the hand-written equations, the physics every arm must obey
// (symmetric positive definite D, the energy identity, conservation of energy), a gravity
// torque worked out by hand from the published UR5 numbers, the joint types, and the errors
// for bad files.
#include <gtest/gtest.h>

#include <kdl/chainfksolverpos_recursive.hpp>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>

#include "blocks/arm/model/two_link_model.hpp"
#include <chrono>
#include <future>
#include <thread>

#include "blocks/arm/model/urdf_model.hpp"
#include "blocks/arm/computed_torque_law.hpp"
#include "blocks/arm/rigid_arm.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/simulator.hpp"
#include "test_support.hpp"

namespace blocksim::testing {
namespace {

using model::UrdfArmModel;

UrdfArmModel urdf_model(const std::string& rel, Eigen::Vector3d g = {0, 0, -9.81}) {
  UrdfArmModel::Options o;
  o.file = source_path(rel);
  o.gravity = g;
  return UrdfArmModel(o);
}

double rel_diff(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) { return (a - b).norm() / std::max(1.0, b.norm()); }

TEST(UrdfArm, TheTwoLinkUrdfIsThePapersArmTo1e12At1000States) {
  const UrdfArmModel u = urdf_model("diagrams/arms/two_link.urdf", {0, -9.81, 0});
  const model::TwoLinkModel t{model::TwoLinkParams{}};
  ASSERT_EQ(u.dof(), 2);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ang(-M_PI, M_PI), vel(-5, 5);
  Eigen::MatrixXd Du(2, 2), Dt(2, 2), C(2, 2);
  Eigen::VectorXd hu(2), Gu(2), Gt(2);
  double worst_D = 0, worst_c = 0, worst_G = 0;
  for (int k = 0; k < 1000; ++k) {
    const Eigen::Vector2d q(ang(rng), ang(rng)), qd(vel(rng), vel(rng));
    u.inertia(q, Du);
    t.inertia(q, Dt);
    u.bias(q, qd, hu);
    u.gravity(q, Gu);
    t.gravity(q, Gt);
    t.coriolis(q, qd, C);
    worst_D = std::max(worst_D, rel_diff(Du, Dt));
    worst_c = std::max(worst_c, rel_diff(hu - Gu, C * qd));  // the Coriolis vector C qd
    worst_G = std::max(worst_G, rel_diff(Gu, Gt));
  }
  EXPECT_LT(worst_D, 1e-12);
  EXPECT_LT(worst_c, 1e-12);
  EXPECT_LT(worst_G, 1e-12);
}

// Runs a shipped diagram from its file (its URDF is relative to it), logging on 1e-3 s.
SimulationResult run_shipped(const std::string& name, double rtol) {
  LoadedDiagram d = load_diagram(source_path("diagrams/" + name + ".json"), registry(), source_tree_includes());
  d.spec.simulation.solver.rtol = rtol;
  d.spec.simulation.solver.atol = rtol * 1e-3;
  d.spec.simulation.output_interval = 1e-3;
  SimulationResult r = simulate(*d.diagram, d.spec.simulation);
  EXPECT_TRUE(r.complete) << name << ": " << r.failure;
  return r;
}

TEST(UrdfArm, Figure5ThroughTheUrdfIsFigure5ToTheSolversTolerance) {
  for (double rtol : {1e-6, 1e-9}) {
    const SimulationResult a = run_shipped("fig5_nmpc_estimator49", rtol);
    const SimulationResult b = run_shipped("fig5_urdf_estimator49", rtol);
    double worst = 0;
    for (double t = 0.1; t <= 5.0; t += 0.1)
      for (const char* s : {"plant.y[0]", "plant.y[1]"})
        worst = std::max(worst, std::abs(value_at(a, s, t) - value_at(b, s, t)));
    // The positions are O(1): the two runs differ by the integration error, which shrinks
    // with the tolerance.
    EXPECT_LT(worst, 1e3 * rtol) << "rtol " << rtol;
    EXPECT_GT(value_at(b, "plant.y[0]", 3.0), 0.5) << "the URDF run moved the arm";
  }
}

class RealArms : public ::testing::TestWithParam<const char*> {};

TEST_P(RealArms, InertiaIsSymmetricPositiveDefiniteAndTheEnergyIdentityHolds) {
  const UrdfArmModel m = urdf_model(GetParam());
  const int n = m.dof();
  auto s = m.make_scratch();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ang(-2.5, 2.5), vel(-2, 2);
  Eigen::MatrixXd D(n, n), Dp(n, n), Dm(n, n);
  Eigen::VectorXd h(n), G(n);
  double worst_identity = 0, largest_term = 0;
  for (int k = 0; k < 200; ++k) {
    Eigen::VectorXd q(n), qd(n);
    for (int i = 0; i < n; ++i) q[i] = ang(rng), qd[i] = vel(rng);
    m.inertia(q, D, s.get());
    EXPECT_LT((D - D.transpose()).norm(), 1e-14 * D.norm());
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(D).eigenvalues().minCoeff(), 0) << "k = " << k;
    // qd^T (Ddot - 2 C) qd = 0: the Coriolis vector does no work against the kinetic
    // energy's change (Ddot by central differences along qd).
    const double e = 1e-6;
    m.inertia(q + e * qd, Dp, s.get());
    m.inertia(q - e * qd, Dm, s.get());
    const Eigen::MatrixXd Ddot = (Dp - Dm) / (2 * e);
    m.bias(q, qd, h, s.get());
    m.gravity(q, G, s.get());
    const double a = qd.dot(Ddot * qd), b = 2 * qd.dot(h - G);
    worst_identity = std::max(worst_identity, std::abs(a - b) / std::max(1e-3, std::abs(a)));
    largest_term = std::max(largest_term, std::abs(a));
  }
  EXPECT_LT(worst_identity, 1e-6);
  EXPECT_GT(largest_term, 1e-2) << "the identity was not trivially 0 = 0";
}

// Potential energy of the chain at q, from the links' centres of mass placed by forward
// kinematics (KDL's FK solver: positions only, no dynamics).
double potential_energy(const UrdfArmModel& m, const Eigen::VectorXd& q, double g) {
  const KDL::Chain& c = m.chain();
  KDL::ChainFkSolverPos_recursive fk(c);
  KDL::JntArray jq(c.getNrOfJoints());
  jq.data = q;
  double V = 0;
  for (unsigned s = 0; s < c.getNrOfSegments(); ++s) {
    KDL::Frame F;
    fk.JntToCart(jq, F, static_cast<int>(s) + 1);
    const KDL::RigidBodyInertia& I = c.getSegment(s).getInertia();
    V += I.getMass() * g * (F * I.getCOG()).z();
  }
  return V;
}

TEST_P(RealArms, EnergyIsConservedWithoutTorqueOrFrictionOver5s) {
  const UrdfArmModel m = urdf_model(GetParam());
  const int n = m.dof();
  nlohmann::json model = {{"type", "urdf"}, {"file", source_path(GetParam())}};
  Eigen::VectorXd q0(n), qd0(n);
  for (int i = 0; i < n; ++i) q0[i] = 0.3 * std::cos(i + 1.0) - (i == 3 ? 1.5 : 0.0), qd0[i] = 0.5 * std::sin(i + 2.0);
  const nlohmann::json d = {
      {"blocksim", 1},
      {"name", "free_arm"},
      {"blocks",
       {{{"name", "plant"},
         {"type", "rigid_arm"},
         {"params",
          {{"model", model},
           {"q0", std::vector<double>(q0.data(), q0.data() + n)},
           {"qd0", std::vector<double>(qd0.data(), qd0.data() + n)}}}},
        {{"name", "zero"}, {"type", "constant"}, {"params", {{"value", std::vector<double>(n, 0.0)}}}}}},
      {"connections", {{{"from", "zero.y"}, {"to", "plant.u"}}}},
      {"simulation",
       {{"t_final", 5.0}, {"solver", "bdf"}, {"rtol", 1e-11}, {"atol", 1e-12}, {"output_interval", 0.05}}},
      {"log", {"plant.x"}}};
  const SimulationResult r = run_json(d);
  ASSERT_TRUE(r.complete) << r.failure;
  const int c0 = r.column("plant.x[0]");
  ASSERT_GE(c0, 0);
  Eigen::MatrixXd D(n, n);
  auto energy = [&](std::size_t row) {
    Eigen::VectorXd q(n), qd(n);
    for (int i = 0; i < n; ++i) q[i] = r.at(row, c0 + i), qd[i] = r.at(row, c0 + n + i);
    m.inertia(q, D);
    return 0.5 * qd.dot(D * qd) + potential_energy(m, q, 9.81);
  };
  const double E0 = energy(0);
  double drift = 0, kinetic_swing = 0;
  for (std::size_t k = 0; k < r.rows(); ++k) {
    drift = std::max(drift, std::abs(energy(k) - E0));
    Eigen::VectorXd qd(n);
    for (int i = 0; i < n; ++i) qd[i] = r.at(k, c0 + n + i);
    kinetic_swing = std::max(kinetic_swing, qd.norm());
  }
  EXPECT_LT(drift / std::abs(E0), 1e-6) << "E0 = " << E0;
  EXPECT_GT(kinetic_swing, 1.0) << "the arm swung";
}

INSTANTIATE_TEST_SUITE_P(Shipped, RealArms, ::testing::Values("diagrams/arms/ur5.urdf", "diagrams/arms/panda.urdf"));

// At q = 0 every UR5 frame has the base's x axis (the DH rotations are about x), so a
// centre of mass's x is its DH frame's origin plus its published x offset, and the joints
// 2 and 3 (axes along -y) hold g m x about the axis. Published numbers, worked by hand.
TEST(UrdfArm, Ur5GravityAtZeroIsTheHandComputedOne) {
  const UrdfArmModel m = urdf_model("diagrams/arms/ur5.urdf");
  const double g = 9.81, a2 = -0.425, a3 = -0.39225;
  const double m2 = 8.393, m3 = 2.33, m456 = 1.219 + 1.219 + 0.1879;
  const double x2 = a2 + 0.2125, x3 = a2 + a3 + 0.15, x456 = a2 + a3;  // COM x, joint 2 at x = 0
  Eigen::VectorXd G(6);
  m.gravity(Eigen::VectorXd::Zero(6), G);
  const double G2 = g * (m2 * x2 + m3 * x3 + m456 * x456);
  const double G3 = g * (m3 * (x3 - a2) + m456 * (x456 - a2));
  EXPECT_NEAR(G[0], 0.0, 1e-12);
  EXPECT_NEAR(G[1], G2, 1e-9 * std::abs(G2));
  EXPECT_NEAR(G[2], G3, 1e-9 * std::abs(G3));
  for (int i = 3; i < 6; ++i) EXPECT_NEAR(G[i], 0.0, 1e-12) << "joint " << i + 1;
  EXPECT_NEAR(G2, -53.80, 0.01);  // sanity of the hand computation itself
}

// Every arm-aware block of the paper takes the UR5: ports sized by the model, finite
// outputs and derivatives; the computed-torque law (15)+(16) gives D(q) v + h(q, qd) with
// v = yrdd - K2 (qd - yrd) - K1 (q - yr) for six joints.
TEST(UrdfArm, ThePapersBlocksTakeASixJointModel) {
  const nlohmann::json ur5 = {{"type", "urdf"}, {"file", source_path("diagrams/arms/ur5.urdf")}};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> r(-1, 1);
  for (const char* type : {"rigid_arm", "high_gain_observer", "nmpc_law", "nmpc_general_law",
                           "feedback_linearization_law", "uncertainty_estimator_45", "uncertainty_estimator_49"}) {
    SCOPED_TRACE(type);
    const BlockPtr b = registry().create(type, {{"model", ur5}});
    std::vector<std::unique_ptr<ScratchBase>> scratch;
    std::vector<ScratchBase*> ptrs;
    for (int i = 0; i < b->num_scratch(); ++i)
      scratch.push_back(b->make_scratch(i)), ptrs.push_back(scratch.back().get());
    std::vector<Eigen::VectorXd> u;
    for (int i = 0; i < b->num_inputs(); ++i) {
      const int sz = b->input_port(i).size;
      EXPECT_TRUE(sz == 6 || sz == 12) << b->input_port(i).name << " has " << sz;
      u.push_back(Eigen::VectorXd::NullaryExpr(sz, [&] { return r(rng); }));
    }
    std::vector<InputSlot> slots;
    for (auto& v : u) slots.push_back({v.data(), static_cast<int>(v.size())});
    Eigen::VectorXd x = Eigen::VectorXd::NullaryExpr(b->num_states(), [&] { return 0.1 * r(rng); });
    const Eigen::VectorXi modes = b->initial_modes();
    const Context ctx(0.1, x.data(), static_cast<int>(x.size()), slots.data(), modes.data(),
                      static_cast<int>(modes.size()), ptrs.data());
    Eigen::VectorXd xd(b->num_states());
    if (b->num_states() > 0) {
      b->calc_derivatives(ctx, xd);
      EXPECT_TRUE(xd.allFinite());
    }
    for (int p = 0; p < b->num_outputs(); ++p) {
      Eigen::VectorXd y(b->output_port(p).size);
      EXPECT_TRUE(y.size() == 6 || y.size() == 12);
      b->calc_output(p, ctx, y);
      EXPECT_TRUE(y.allFinite()) << b->output_port(p).name;
      if (std::string(type) == "feedback_linearization_law") {
        const auto& law = static_cast<const blocks::FeedbackLinearizationLaw&>(*b);
        const UrdfArmModel m = urdf_model("diagrams/arms/ur5.urdf");
        // inputs: q, qd, yr, yrd, yrdd, eta (unset here: random too)
        const Eigen::VectorXd v = u[4] - law.K2().cwiseProduct(u[1] - u[3]) - law.K1().cwiseProduct(u[0] - u[2]);
        Eigen::MatrixXd D(6, 6);
        Eigen::VectorXd h(6);
        m.inertia(u[0], D);
        m.bias(u[0], u[1], h);
        EXPECT_LT((y - (D * v + h - u[5])).norm(), 1e-9 * y.norm());
      }
    }
  }
}

std::string write_temp(const std::string& name, const std::string& text) {
  const auto p = std::filesystem::temp_directory_path() / ("blocksim_urdf_test_" + name + ".urdf");
  std::ofstream(p) << text;
  return p.string();
}

std::string inertial(double m, const std::string& xyz, double ixx = 0.01, double iyy = 0.01, double izz = 0.01) {
  return "<inertial><origin xyz=\"" + xyz + "\"/><mass value=\"" + std::to_string(m) + "\"/><inertia ixx=\"" +
         std::to_string(ixx) + "\" iyy=\"" + std::to_string(iyy) + "\" izz=\"" + std::to_string(izz) +
         "\" ixy=\"0\" ixz=\"0\" iyz=\"0\"/></inertial>";
}

// A prismatic lift (z), a fixed bracket with mass, a revolute joint about y and a
// continuous joint about the link's x carrying an off-axis mass: gravity by hand.
//   z of link 2's COM = q1 + zb - lc sin q2; of link 3's COM = q1 + zb - L sin q2 + r cos q3 cos q2.
TEST(UrdfArm, PrismaticFixedRevoluteAndContinuousJointsHaveTheHandComputedGravity) {
  const double m1 = 2, mb = 0.5, m2 = 3, m3 = 1, lc = 0.4, L = 0.8, r = 0.1, zb = 0.2, g = 9.81;
  const std::string text =
      "<robot name=\"mixed\"><link name=\"world\"/>"
      "<joint name=\"lift\" type=\"prismatic\"><parent link=\"world\"/><child link=\"carriage\"/>"
      "<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"500\" velocity=\"1\"/></joint>"
      "<link name=\"carriage\">" +
      inertial(m1, "0 0 0") +
      "</link>"
      "<joint name=\"bracket\" type=\"fixed\"><parent link=\"carriage\"/><child link=\"bracket\"/>"
      "<origin xyz=\"0 0 " +
      std::to_string(zb) +
      "\"/></joint>"
      "<link name=\"bracket\">" +
      inertial(mb, "0 0 0") +
      "<visual><geometry><box size=\"1 1 1\"/></geometry></visual></link>"
      "<joint name=\"shoulder\" type=\"revolute\"><parent link=\"bracket\"/><child link=\"arm\"/>"
      "<axis xyz=\"0 1 0\"/><limit lower=\"-2\" upper=\"2\" effort=\"100\" velocity=\"3\"/></joint>"
      "<link name=\"arm\">" +
      inertial(m2, std::to_string(lc) + " 0 0") +
      "</link>"
      "<joint name=\"roll\" type=\"continuous\"><parent link=\"arm\"/><child link=\"hand\"/>"
      "<origin xyz=\"" +
      std::to_string(L) +
      " 0 0\"/><axis xyz=\"1 0 0\"/></joint>"
      "<link name=\"hand\">" +
      inertial(m3, "0 0 " + std::to_string(r)) +
      "</link>"
      "<transmission name=\"t\"><type>SimpleTransmission</type></transmission>"
      "<gazebo reference=\"arm\"/></robot>";
  UrdfArmModel::Options o;
  o.file = write_temp("mixed", text);
  const UrdfArmModel m(o);
  ASSERT_EQ(m.dof(), 3);
  EXPECT_EQ(m.joint_names(), (std::vector<std::string>{"lift", "shoulder", "roll"}));
  const model::JointLimits* lim = m.joint_limits();
  EXPECT_EQ(lim->upper[0], 1.0);
  EXPECT_EQ(lim->effort[1], 100.0);
  EXPECT_TRUE(std::isinf(lim->upper[2])) << "a continuous joint has no position limit";
  Eigen::VectorXd G(3);
  for (const Eigen::Vector3d& q : {Eigen::Vector3d(0.1, 0.3, -0.7), Eigen::Vector3d(-0.5, -1.2, 2.0)}) {
    m.gravity(q, G);
    const double c2 = std::cos(q[1]), s2 = std::sin(q[1]), c3 = std::cos(q[2]), s3 = std::sin(q[2]);
    EXPECT_NEAR(G[0], g * (m1 + mb + m2 + m3), 1e-12);
    EXPECT_NEAR(G[1], g * (-m2 * lc * c2 + m3 * (-L * c2 - r * c3 * s2)), 1e-12);
    EXPECT_NEAR(G[2], -g * m3 * r * s3 * c2, 1e-12);
  }
}

// An inertial frame turned by rpy is the same body as its tensor written in the link's axes:
// a box turned by yaw pi/6 against its moments turned by hand (Ixx = a c^2 + b s^2,
// Iyy = a s^2 + b c^2, Ixy = (a - b) s c).
TEST(UrdfArm, AnInertialsRotationTurnsItsTensor) {
  auto arm = [](const std::string& name, const std::string& rpy, const std::string& tensor) {
    const std::string j = "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>";
    return write_temp(
        name,
        "<robot name=\"r\"><link name=\"b\"/>"
        "<joint name=\"j1\" type=\"revolute\"><parent link=\"b\"/><child link=\"l1\"/><axis xyz=\"0 0 1\"/>" +
            j + "</joint><link name=\"l1\">" + inertial(1, "0.2 0 0") +
            "</link>"
            "<joint name=\"j2\" type=\"revolute\"><parent link=\"l1\"/><child link=\"l2\"/><origin xyz=\"0.4 0 0\"/>"
            "<axis xyz=\"1 0 0\"/>" +
            j + "</joint><link name=\"l2\"><inertial><origin xyz=\"0.1 0.05 0\" rpy=\"" + rpy +
            "\"/><mass value=\"2\"/><inertia " + tensor +
            " ixz=\"0\" iyz=\"0\" izz=\"0.05\"/></inertial></link></robot>");
  };
  const double A = 0.1, B = 0.2, th = M_PI / 6, c = std::cos(th), s = std::sin(th);
  auto num = [](double v) {
    std::ostringstream o;
    o << std::setprecision(17) << v;
    return o.str();
  };
  UrdfArmModel::Options oa, ob;
  oa.file = arm("turned", "0 0 " + num(th), "ixx=\"" + num(A) + "\" iyy=\"" + num(B) + "\" ixy=\"0\"");
  ob.file = arm("written", "0 0 0",
                "ixx=\"" + num(A * c * c + B * s * s) + "\" iyy=\"" + num(A * s * s + B * c * c) + "\" ixy=\"" +
                    num((A - B) * s * c) + "\"");
  const UrdfArmModel ma(oa), mb(ob);
  Eigen::MatrixXd Da(2, 2), Db(2, 2);
  for (double q2 : {0.0, 0.7, -2.0}) {
    const Eigen::Vector2d q(0.3, q2);
    ma.inertia(q, Da);
    mb.inertia(q, Db);
    EXPECT_LT(rel_diff(Da, Db), 1e-12) << "q2 = " << q2 << "\n" << Da << "\n" << Db;
  }
}

std::string model_error_of(const std::string& type, const nlohmann::json& params) {
  try {
    registry().create(type, params);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string model_error(const nlohmann::json& model) { return model_error_of("rigid_arm", {{"model", model}}); }

TEST(UrdfArm, BadFilesAreNamedWithTheReason) {
  const std::string good = source_path("diagrams/arms/two_link.urdf");
  auto with = [](const std::string& file) { return nlohmann::json{{"type", "urdf"}, {"file", file}}; };
  EXPECT_THAT(model_error(with("/nonexistent/arm.urdf")), ::testing::HasSubstr("cannot read the URDF file"));
  // A device never ends and a directory is no file: refused before reading.
  EXPECT_THAT(model_error(with("/dev/zero")), ::testing::HasSubstr("not a regular file"));
  EXPECT_THAT(model_error(with("/tmp")), ::testing::HasSubstr("is a directory"));
  EXPECT_THAT(model_error(with(write_temp("badxml", "<robot name=\"x\"><link name=\"a\"></robot>"))),
              ::testing::HasSubstr("is not a valid URDF file"));
  EXPECT_THAT(model_error({{"type", "urdf"}, {"file", good}, {"tip", "link9"}}),
              ::testing::HasSubstr("no link \"link9\" (tip)"));
  EXPECT_THAT(model_error({{"type", "urdf"}, {"file", good}, {"base", "link2"}, {"tip", "link1"}}),
              ::testing::HasSubstr("is not an ancestor"));
  EXPECT_THAT(model_error({{"type", "urdf"}, {"file", good}, {"color", "red"}}),
              ::testing::HasSubstr("unknown setting"));
  EXPECT_THAT(model_error({{"type", "urdf"}}), ::testing::HasSubstr("needs \"file\""));
  const std::string tree =
      "<robot name=\"t\"><link name=\"b\"/>"
      "<joint name=\"j1\" type=\"revolute\"><parent link=\"b\"/><child link=\"l1\"/><axis xyz=\"0 0 1\"/>"
      "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint><link name=\"l1\">" +
      inertial(1, "0.1 0 0") +
      "</link>"
      "<joint name=\"j2\" type=\"revolute\"><parent link=\"l1\"/><child link=\"l2\"/><axis xyz=\"0 0 1\"/>"
      "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint><link name=\"l2\">" +
      inertial(1, "0.1 0 0") +
      "</link>"
      "<joint name=\"j3\" type=\"revolute\"><parent link=\"l1\"/><child link=\"l3\"/><axis xyz=\"0 0 1\"/>"
      "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint><link name=\"l3\">" +
      inertial(1, "0.1 0 0") + "</link></robot>";
  const std::string tree_file = write_temp("tree", tree);
  EXPECT_THAT(model_error({{"type", "urdf"}, {"file", tree_file}, {"tip", "l2"}}), ::testing::HasSubstr("branches"));
  EXPECT_THAT(model_error(with(tree_file)), ::testing::HasSubstr("say which link is the tip"));
  auto one_link = [&](const std::string& inert) {
    return write_temp(
        "one",
        "<robot name=\"o\"><link name=\"b\"/><joint name=\"j\" type=\"revolute\"><parent link=\"b\"/>"
        "<child link=\"l\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/>"
        "</joint><link name=\"l\">" +
            inert + "</link></robot>");
  };
  EXPECT_THAT(model_error(with(one_link(inertial(0, "0 0 0")))), ::testing::HasSubstr("mass must be > 0"));
  EXPECT_THAT(model_error(with(one_link(inertial(-1, "0 0 0")))), ::testing::HasSubstr("mass must be > 0"));
  EXPECT_THAT(model_error(with(one_link(inertial(1, "0 0 0", 0.01, 0.01, -0.01)))),
              ::testing::HasSubstr("not positive definite"));
  EXPECT_THAT(model_error(with(one_link(""))), ::testing::HasSubstr("moves no mass"));
  // The error is at the setting that is wrong, in the block's parameters.
  EXPECT_THAT(model_error(with("/nonexistent/arm.urdf")), ::testing::HasSubstr("model/file"));
  EXPECT_THAT(model_error({{"type", "urdf"}, {"file", good}, {"tip", "link9"}}), ::testing::HasSubstr("model/tip"));
  EXPECT_THAT(
      model_error({{"type", "urdf"}, {"file", good}, {"payload", {{"mass", 1}, {"inertia", {1, 1, -1, 0, 0, 0}}}}}),
      ::testing::HasSubstr("model/payload"));
}

TEST(UrdfArm, AKinematicLoopIsRefusedNotWalkedForEver) {
  // j3 makes l1, the parent of l2, the child of l2: base -> l1 -> l2 -> l1 -> ...
  auto joint = [](const std::string& name, const std::string& parent, const std::string& child) {
    return "<joint name=\"" + name + "\" type=\"revolute\"><parent link=\"" + parent + "\"/><child link=\"" + child +
           "\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>";
  };
  const std::string loop =
      write_temp("loop", "<robot name=\"loop\"><link name=\"b\"/><link name=\"l1\">" + inertial(1, "0.1 0 0") +
                             "</link><link name=\"l2\">" + inertial(1, "0.1 0 0") + "</link>" + joint("j1", "b", "l1") +
                             joint("j2", "l1", "l2") + joint("j3", "l2", "l1") + "</robot>");
  // On a thread of its own, so that a regression fails the test instead of hanging it.
  // (Detached: a thread that never ends is left behind, and dies with the process.)
  std::packaged_task<std::string()> task([loop] {
    return model_error({{"type", "urdf"}, {"file", loop}, {"tip", "l2"}});
  });
  std::future<std::string> result = task.get_future();
  std::thread(std::move(task)).detach();
  ASSERT_EQ(result.wait_for(std::chrono::seconds(30)), std::future_status::ready) << "the loop was walked for ever";
  const std::string err = result.get();
  EXPECT_THAT(err, ::testing::HasSubstr("kinematic loop through link")) << err;
  EXPECT_THAT(err, ::testing::HasSubstr("model/file")) << err;
}

TEST(UrdfArm, ASaturationTakesTheUrdfsEffortLimits) {
  const BlockPtr sat = registry().create(
      "saturation", {{"effort_limits_of", {{"type", "urdf"}, {"file", source_path("diagrams/arms/ur5.urdf")}}},
                     {"zero_crossings", false}});
  ASSERT_EQ(sat->input_port(0).size, 6);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(6, 1e3);
  const InputSlot slot{u.data(), 6};
  const Context ctx(0.0, nullptr, 0, &slot);
  Eigen::VectorXd y(6);
  sat->calc_output(0, ctx, y);
  Eigen::VectorXd expect(6);
  expect << 150, 150, 150, 28, 28, 28;  // the URDF's <limit effort>
  EXPECT_EQ(y, expect);
  EXPECT_THAT(model_error_of("saturation", {{"effort_limits_of", {{"type", "two_link"}}}}),
              ::testing::HasSubstr("has no effort limits"));
}

TEST(UrdfArm, APositionLimitEndsTheRunNamingTheJoint) {
  // The two-link URDF's joints stop at +-3.14159; the free arm, released at q1 = 3 rad (nearly
  // horizontal), falls through joint 1's upper limit.
  const nlohmann::json model = {
      {"type", "urdf"}, {"file", source_path("diagrams/arms/two_link.urdf")}, {"gravity", {0, -9.81, 0}}};
  nlohmann::json d = {{"blocksim", 1},
                      {"name", "falling"},
                      {"blocks",
                       {{{"name", "plant"},
                         {"type", "rigid_arm"},
                         {"params", {{"model", model}, {"q0", {3.0, 0}}, {"position_limits", "stop"}}}},
                        {{"name", "zero"}, {"type", "constant"}, {"params", {{"value", {0, 0}}}}}}},
                      {"connections", {{{"from", "zero.y"}, {"to", "plant.u"}}}},
                      {"simulation", {{"t_final", 10.0}, {"output_interval", 0.01}}},
                      {"log", {"plant.y"}}};
  const SimulationResult r = run_json(d);
  EXPECT_FALSE(r.complete);
  EXPECT_THAT(r.failure, ::testing::HasSubstr("position limit"));
  EXPECT_GT(r.rows(), 10u) << "the run kept what it computed";
  d["blocks"][0]["params"]["position_limits"] = "ignore";
  EXPECT_TRUE(run_json(d).complete);
}

}  // namespace
}  // namespace blocksim::testing
