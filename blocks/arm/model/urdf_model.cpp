#include "blocks/arm/model/urdf_model.hpp"

#include <console_bridge/console.h>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <urdf_parser/urdf_parser.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include "framework/core/text_file.hpp"
#include "framework/core/params.hpp"

namespace blocksim::model {

namespace {

// A problem with the file or with one of the model's settings (`key`: where to report it).
struct UrdfError : std::invalid_argument {
  UrdfError(const std::string& why, std::string k) : std::invalid_argument(why), key(std::move(k)) {}
  std::string key;
};

[[noreturn]] void fail(const std::string& why, const std::string& key = "file") { throw UrdfError(why, key); }

// urdfdom reports through console_bridge (to stderr); the messages are collected instead,
// for the error. console_bridge's handler is global: one parse at a time.
class CollectMessages final : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) text_ += (text_.empty() ? "" : "; ") + text;
  }
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

urdf::ModelInterfaceSharedPtr parse(const std::string& file) {
  // Regular files only, and at most the diagrams' size limit: a FIFO would block, a device
  // such as /dev/zero never end.
  Diagnostics diags;
  std::string text;
  if (!read_text_file(file, text, diags, "URDF"))
    fail("cannot read the URDF file \"" + file + "\": " + diags.items().front().message);
  static std::mutex console;
  const std::lock_guard<std::mutex> lock(console);
  CollectMessages messages;
  console_bridge::useOutputHandler(&messages);
  urdf::ModelInterfaceSharedPtr m;
  try {
    m = urdf::parseURDF(text);
  } catch (const std::exception& e) {
    console_bridge::restorePreviousOutputHandler();
    fail("\"" + file + "\" is not a valid URDF file: " + e.what());
  }
  console_bridge::restorePreviousOutputHandler();
  if (!m)
    fail("\"" + file +
         "\" is not a valid URDF file: " + (messages.text().empty() ? "urdfdom refused it" : messages.text()));
  return m;
}

KDL::Frame to_kdl(const urdf::Pose& p) {
  double x, y, z, w;
  p.rotation.getQuaternion(x, y, z, w);
  return KDL::Frame(KDL::Rotation::Quaternion(x, y, z, w), KDL::Vector(p.position.x, p.position.y, p.position.z));
}

Eigen::Matrix3d inertia_matrix(double ixx, double iyy, double izz, double ixy, double ixz, double iyz) {
  Eigen::Matrix3d I;
  I << ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz;
  return I;
}

// The rigid-body inertia of `I` (about the centre of mass `c`, axes of `R`, mass m) in the
// link's frame: KDL takes the rotational inertia about the centre of mass in link axes.
KDL::RigidBodyInertia body_inertia(double m, const Eigen::Vector3d& c, const Eigen::Matrix3d& R,
                                   const Eigen::Matrix3d& I) {
  const Eigen::Matrix3d Il = R * I * R.transpose();
  return KDL::RigidBodyInertia(m, KDL::Vector(c.x(), c.y(), c.z()),
                               KDL::RotationalInertia(Il(0, 0), Il(1, 1), Il(2, 2), Il(0, 1), Il(0, 2), Il(1, 2)));
}

void check_inertia(const std::string& what, double mass, const Eigen::Matrix3d& I) {
  if (!(mass > 0) || !std::isfinite(mass))
    fail(what + " has mass " + std::to_string(mass) +
         ": a body's mass must be > 0 (leave <inertial> out for a massless link)");
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(I, Eigen::EigenvaluesOnly);
  if (!I.allFinite() || !(es.eigenvalues().minCoeff() > 0))
    fail(what + "'s inertia about its centre of mass is not positive definite (eigenvalues " +
         std::to_string(es.eigenvalues()[0]) + ", " + std::to_string(es.eigenvalues()[1]) + ", " +
         std::to_string(es.eigenvalues()[2]) + ")");
}

KDL::RigidBodyInertia link_inertia(const urdf::Link& link) {
  if (!link.inertial) return KDL::RigidBodyInertia::Zero();
  const urdf::Inertial& in = *link.inertial;
  const Eigen::Matrix3d I = inertia_matrix(in.ixx, in.iyy, in.izz, in.ixy, in.ixz, in.iyz);
  check_inertia("link \"" + link.name + "\"", in.mass, I);
  double x, y, z, w;
  in.origin.rotation.getQuaternion(x, y, z, w);
  const Eigen::Matrix3d R = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  const Eigen::Vector3d c(in.origin.position.x, in.origin.position.y, in.origin.position.z);
  return body_inertia(in.mass, c, R, I);
}

bool has_mass(const urdf::Link& link) {
  if (link.inertial && link.inertial->mass != 0) return true;
  for (const auto& c : link.child_links)
    if (has_mass(*c)) return true;
  return false;
}

std::string names(const std::vector<urdf::LinkSharedPtr>& links) {
  std::string s;
  for (const auto& l : links) s += (s.empty() ? "\"" : ", \"") + l->name + "\"";
  return s;
}

// The chain is copied into every scratch: KDL's joints cache their last pose in mutable
// members (Joint::pose), so two threads evaluating one KDL::Chain race even through const
// calls (found as runs that failed at random times when the writer thread evaluated the
// logged outputs while the integrator stepped).
struct KdlScratch final : RigidArmModel::Scratch {
  KdlScratch(const KDL::Chain& c, const KDL::Vector& g)
      : chain(c),
        dyn(chain, g),
        rne(chain, g),
        q(c.getNrOfJoints()),
        qd(c.getNrOfJoints()),
        zero(c.getNrOfJoints()),
        tau(c.getNrOfJoints()),
        H(c.getNrOfJoints()),
        f_ext(c.getNrOfSegments(), KDL::Wrench::Zero()) {}
  KdlScratch(const KdlScratch&) = delete;  // the solvers refer to `chain`
  KdlScratch& operator=(const KdlScratch&) = delete;
  KDL::Chain chain;
  KDL::ChainDynParam dyn;
  KDL::ChainIdSolver_RNE rne;
  KDL::JntArray q, qd, zero, tau;
  KDL::JntSpaceInertiaMatrix H;
  KDL::Wrenches f_ext;
};

KdlScratch& kdl(RigidArmModel::Scratch* s) { return static_cast<KdlScratch&>(*s); }

}  // namespace

namespace {
// A joint whose child is an ancestor of its parent closes a kinematic loop: every walk of
// the tree (to the root, down to a leaf, the masses below a link) would go round it for
// ever. Each link's way up to the root is at most as long as there are links.
void refuse_kinematic_loops(const urdf::ModelInterface& m) {
  const std::size_t n = m.links_.size();
  for (const auto& [name, link] : m.links_) {
    std::size_t up = 0;
    for (urdf::LinkConstSharedPtr l = link; l; l = l->getParent())
      if (++up > n) {
        // The links hold their children by shared_ptr: round a loop they hold each other,
        // and the model would never be freed. Cut every link's children first.
        for (const auto& [other, l2] : m.links_) {
          l2->child_links.clear();
          l2->child_joints.clear();
        }
        fail("the joints make a kinematic loop through link \"" + name +
                 "\" (a joint's child is an ancestor of its "
                 "parent): blocksim models a serial chain from base to tip",
             "file");
      }
  }
}
}  // namespace

UrdfArmModel::UrdfArmModel(const Options& o) : options_(o) {
  const urdf::ModelInterfaceSharedPtr m = parse(o.file);
  refuse_kinematic_loops(*m);
  const std::string base = o.base.empty() ? m->getRoot()->name : o.base;
  urdf::LinkConstSharedPtr base_link = m->getLink(base);
  if (!base_link) fail("the URDF has no link \"" + base + "\" (base)", "base");
  std::string tip = o.tip;
  if (tip.empty()) {  // the only leaf below the base
    urdf::LinkConstSharedPtr l = base_link;
    while (l->child_links.size() == 1) l = l->child_links.front();
    if (!l->child_links.empty())
      fail("link \"" + l->name + "\" has several children (" + names(l->child_links) +
               "): say which link is the tip (\"tip\")",
           "file");
    tip = l->name;
  }
  urdf::LinkConstSharedPtr tip_link = m->getLink(tip);
  if (!tip_link) fail("the URDF has no link \"" + tip + "\" (tip)", "tip");

  // The path from tip up to base.
  std::vector<urdf::LinkConstSharedPtr> path;
  for (urdf::LinkConstSharedPtr l = tip_link; l->name != base; l = l->getParent()) {
    if (!l->getParent())
      fail("link \"" + base + "\" is not an ancestor of link \"" + tip + "\"", o.tip.empty() ? "base" : "tip");
    path.push_back(l);
  }
  if (path.empty()) fail("base and tip are the same link \"" + base + "\": the chain has no joint", "tip");
  std::reverse(path.begin(), path.end());

  for (std::size_t i = 0; i < path.size(); ++i) {
    const urdf::Link& link = *path[i];
    // Anything hanging off the chain that has mass would be silently left out: refuse it.
    const urdf::Link* next = i + 1 < path.size() ? path[i + 1].get() : nullptr;
    for (const auto& c : link.child_links)
      if (c.get() != next && has_mass(*c))
        fail(next ? "link \"" + link.name + "\" branches (children " + names(link.child_links) + ") and \"" + c->name +
                        "\" carries mass: blocksim models a serial chain from base to tip"
                  : "link \"" + c->name + "\" beyond the tip \"" + tip +
                        "\" carries mass: choose a tip further out, or remove its <inertial>");
    const urdf::Joint& j = *link.parent_joint;
    const KDL::Frame F = to_kdl(j.parent_to_joint_origin_transform);
    const KDL::Vector axis(j.axis.x, j.axis.y, j.axis.z);
    KDL::Joint joint;
    const double inf = std::numeric_limits<double>::infinity();
    double lower = -inf, upper = inf, effort = 0, velocity = 0;
    switch (j.type) {
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
      case urdf::Joint::PRISMATIC:
        if (axis.Norm() == 0) fail("joint \"" + j.name + "\" has a zero axis");
        joint = KDL::Joint(j.name, F.p, F.M * (axis / axis.Norm()),
                           j.type == urdf::Joint::PRISMATIC ? KDL::Joint::TransAxis : KDL::Joint::RotAxis);
        if (j.limits) {
          if (j.type != urdf::Joint::CONTINUOUS) lower = j.limits->lower, upper = j.limits->upper;
          effort = j.limits->effort;
          velocity = j.limits->velocity;
        }
        break;
      case urdf::Joint::FIXED:
        joint = KDL::Joint(j.name, KDL::Joint::Fixed);
        break;
      default:
        fail("joint \"" + j.name +
             "\" is floating or planar: only revolute, continuous, prismatic and fixed joints are modelled");
    }
    KDL::RigidBodyInertia I = link_inertia(link);
    if (i + 1 == path.size() && o.payload.mass != 0) {
      const auto& p = o.payload;
      const Eigen::Matrix3d Ip =
          inertia_matrix(p.inertia[0], p.inertia[1], p.inertia[2], p.inertia[3], p.inertia[4], p.inertia[5]);
      if (!(p.mass > 0)) fail("the payload's mass must be > 0", "payload");
      try {
        if (!Ip.isZero()) check_inertia("the payload", p.mass, Ip);  // zero: a point mass
      } catch (const UrdfError& e) {
        fail(e.what(), "payload");
      }
      I = I + body_inertia(p.mass, p.com, Eigen::Matrix3d::Identity(), Ip);
    }
    chain_.addSegment(KDL::Segment(link.name, joint, F, I));
    if (joint.getType() != KDL::Joint::Fixed) {
      joint_names_.push_back(j.name);
      auto grow = [](Eigen::VectorXd& v, double x) {
        v.conservativeResize(v.size() + 1);
        v[v.size() - 1] = x;
      };
      grow(limits_.lower, lower);
      grow(limits_.upper, upper);
      grow(limits_.effort, effort);
      grow(limits_.velocity, velocity);
    }
  }
  options_.base = base;
  options_.tip = tip;
  if (dof() == 0) fail("the chain from \"" + base + "\" to \"" + tip + "\" has only fixed joints");
  // Every joint must move some mass: D(q) positive definite at q = 0.
  Eigen::MatrixXd D(dof(), dof());
  inertia(Eigen::VectorXd::Zero(dof()), D);
  Eigen::LLT<Eigen::MatrixXd> llt(D);
  if (llt.info() != Eigen::Success)
    fail("the inertia matrix D(q) of the chain from \"" + base + "\" to \"" + tip +
         "\" is not positive definite at q = 0: a joint moves no mass");
}

std::string UrdfArmModel::describe() const {
  return "urdf " + options_.file + " (" + options_.base + " to " + options_.tip + ", " + std::to_string(dof()) +
         " joints)";
}

std::unique_ptr<RigidArmModel::Scratch> UrdfArmModel::make_scratch() const {
  const auto& g = options_.gravity;
  return std::make_unique<KdlScratch>(chain_, KDL::Vector(g.x(), g.y(), g.z()));
}

void UrdfArmModel::calc_inertia(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::MatrixXd> D,
                                Scratch* s) const {
  KdlScratch& k = kdl(s);
  k.q.data = q;
  k.dyn.JntToMass(k.q, k.H);
  D = k.H.data;
}

void UrdfArmModel::calc_bias(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                             Eigen::Ref<Eigen::VectorXd> h, Scratch* s) const {
  KdlScratch& k = kdl(s);
  k.q.data = q;
  k.qd.data = qd;
  k.rne.CartToJnt(k.q, k.qd, k.zero, k.f_ext, k.tau);  // inverse dynamics at qdd = 0: C qd + G
  h = k.tau.data;
}

void UrdfArmModel::calc_gravity(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> G,
                                Scratch* s) const {
  KdlScratch& k = kdl(s);
  k.q.data = q;
  k.dyn.JntToGravity(k.q, k.tau);
  G = k.tau.data;
}

namespace {

std::string string_member(const nlohmann::json& j, const char* key, bool required) {
  if (!j.contains(key)) {
    if (required) reject(j, std::string(": a \"urdf\" model needs \"") + key + "\"");
    return {};
  }
  if (!j[key].is_string() || j[key].get<std::string>().empty())
    reject_at(j, std::string("/") + key, "must be a non-empty string");
  return j[key].get<std::string>();
}

template <int N>
Eigen::Matrix<double, N, 1> numbers(const nlohmann::json& j, const std::string& path, const nlohmann::json& v) {
  if (!v.is_array() || v.size() != N) reject_at(j, path, "must be an array of " + std::to_string(N) + " numbers");
  Eigen::Matrix<double, N, 1> out;
  for (int i = 0; i < N; ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
      reject_at(j, path + "/" + std::to_string(i), "must be a finite number");
    out[i] = v[i].get<double>();
  }
  return out;
}

}  // namespace

std::unique_ptr<RigidArmModel> make_urdf_arm_model(const nlohmann::json& j) {
  for (const auto& [k, v] : j.items())
    if (k != "type" && k != "file" && k != "base" && k != "tip" && k != "gravity" && k != "payload")
      reject_at(j, "/" + k, ": unknown setting of a \"urdf\" model (known: file, base, tip, gravity, payload)");
  UrdfArmModel::Options o;
  o.file = string_member(j, "file", true);
  o.base = string_member(j, "base", false);
  o.tip = string_member(j, "tip", false);
  if (j.contains("gravity")) o.gravity = numbers<3>(j, "/gravity", j["gravity"]);
  if (j.contains("payload")) {
    const nlohmann::json& p = j["payload"];
    if (!p.is_object())
      reject_at(j, "/payload", "must be an object {\"mass\": ..., \"com\": [...], \"inertia\": [...]}");
    for (const auto& [k, v] : p.items()) {
      if (k == "mass") {
        if (!v.is_number() || !(v.get<double>() > 0) || !std::isfinite(v.get<double>()))
          reject_at(j, "/payload/mass", "must be a number > 0 [kg]");
        o.payload.mass = v.get<double>();
      } else if (k == "com") {
        o.payload.com = numbers<3>(j, "/payload/com", v);
      } else if (k == "inertia") {
        o.payload.inertia = numbers<6>(j, "/payload/inertia", v);
      } else {
        reject_at(j, "/payload/" + k, ": unknown payload setting (known: mass, com, inertia)");
      }
    }
    if (o.payload.mass == 0) reject_at(j, "/payload", "needs a \"mass\"");
  }
  try {
    return std::make_unique<UrdfArmModel>(o);
  } catch (const UrdfError& e) {
    reject_at(j, "/" + e.key, std::string(": ") + e.what());
  } catch (const std::invalid_argument& e) {
    reject_at(j, "/file", std::string(": ") + e.what());
  }
}

}  // namespace blocksim::model
