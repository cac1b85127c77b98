// A rigid-arm model read from a URDF file: the serial chain from a base link to a tip link,
// converted to a KDL chain, with D(q) and G(q) from KDL's ChainDynParam and the bias torques
// h = C(q, qd) qd + G(q) from one recursive Newton-Euler pass (ChainIdSolver_RNE).
//
// The "model" object:
//   {"type": "urdf", "file": "arms/ur5.urdf",   relative to the diagram's folder
//    "base": "base_link", "tip": "tool0",       default: the root link / the only leaf
//    "gravity": [0, 0, -9.81],                  in the base link's frame [m/s^2]
//    "payload": {"mass": 2, "com": [0, 0, 0.05], "inertia": [ixx, iyy, izz, ixy, ixz, iyz]}}
//                                              added to the tip link (its frame)
//
// Revolute, continuous and prismatic joints move; fixed joints join their links to the
// link before; floating and planar joints are refused. Tags the dynamics do not use
// (visual, collision, transmission, gazebo ...) are ignored. A link of the chain with a
// massive branch (a tree, not a chain), a link with zero or negative mass or an inertia
// that is not positive definite, an unknown link and a file that is not URDF are rejected
// with the reason, at the "model" parameter's JSON path.
//
// KDL's solvers keep buffers and its joints cache their pose: each run's workspace gets its
// own solvers and its own copy of the chain (make_scratch()), so one model serves runs on
// several threads; with them the dynamics allocate nothing per call.
#pragma once

#include <kdl/chain.hpp>

#include "blocks/arm/model/rigid_arm_model.hpp"

#include <string>
#include <vector>

namespace blocksim::model {

class UrdfArmModel final : public RigidArmModel {
 public:
  struct Payload {
    double mass = 0.0;
    Eigen::Vector3d com = Eigen::Vector3d::Zero();
    Eigen::Matrix<double, 6, 1> inertia = Eigen::Matrix<double, 6, 1>::Zero();  // ixx iyy izz ixy ixz iyz
  };
  struct Options {
    std::string file;       // path of the URDF file (as opened)
    std::string base, tip;  // empty: the root link / the only leaf
    Eigen::Vector3d gravity{0.0, 0.0, -9.81};
    Payload payload;
  };
  // Reads and checks the file; throws std::invalid_argument (naming the setting at fault)
  // with the reason.
  explicit UrdfArmModel(const Options& o);

  int dof() const override { return static_cast<int>(chain_.getNrOfJoints()); }
  std::string describe() const override;
  const JointLimits* joint_limits() const override { return &limits_; }
  std::unique_ptr<Scratch> make_scratch() const override;
  const KDL::Chain& chain() const { return chain_; }
  const std::vector<std::string>& joint_names() const { return joint_names_; }

 protected:
  void calc_inertia(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::MatrixXd> D,
                    Scratch* s) const override;
  void calc_bias(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                 Eigen::Ref<Eigen::VectorXd> h, Scratch* s) const override;
  void calc_gravity(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> G,
                    Scratch* s) const override;

 private:
  Options options_;
  KDL::Chain chain_;  // copied into every scratch (KDL's joints are not thread-safe)
  std::vector<std::string> joint_names_;
  JointLimits limits_;
};

// The "model" object of type "urdf" (`j`, the block's settings member, for rejections).
std::unique_ptr<RigidArmModel> make_urdf_arm_model(const nlohmann::json& j);

}  // namespace blocksim::model
