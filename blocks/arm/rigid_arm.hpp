// rigid_arm: the plant of any serial arm behind the RigidArmModel interface (a URDF arm, or
// the paper's two-link arm), n joints, with optional joint friction.
//
//   inputs:  u  (n) applied torque [N m or N]     -- no feedthrough
//            b  (n) disturbance torque            -- optional (zeros), no feedthrough
//   outputs: y  (n) joint positions q
//            qd (n) joint velocities
//            x  (2n) full state [q; qd]
//            qdd (n) joint accelerations (an ideal accelerometer; reads u and b directly)
//   states:  q (n), qd (n); initial values q0, qd0
//
//   D(q) qdd + C(q, qd) qd + G(q) + Fr(qd) = u + b                        (eq. 3)
//
// The friction laws are two_link_arm's (stick_slip with events, tanh, sign; Fc, Fv a
// number or one per joint). "position_limits": "stop" ends the run with an error naming the
// joint when a joint reaches a position limit of its model (a URDF's <limit>), found as a
// state event; "ignore" (default) does not watch them. The Jacobian is analytic when the
// model has partial derivatives (two_link), differenced by the engine otherwise.
#pragma once

#include <memory>

#include "blocks/arm/model/rigid_arm_model.hpp"
#include "blocks/arm/model/stick_slip.hpp"
#include "blocks/arm/model/two_link_model.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class RigidArm : public LeafBlock<RigidArm> {
 public:
  struct Settings {
    nlohmann::json model;
    Eigen::VectorXd q0, qd0, Fc, Fv;
    std::string friction, position_limits = "ignore";
    double v_eps;
  };
  explicit RigidArm(const Settings& s);
  // The arm of a given model; s.model is not read (two_link_arm).
  RigidArm(const Settings& s, std::unique_ptr<model::RigidArmModel> model);
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return model_->has_derivatives(); }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();
  const model::RigidArmModel& arm() const { return *model_; }

 private:
  enum class Friction { StickSlip, Tanh, Sign };
  struct Work {  // per run
    explicit Work(const model::RigidArmModel& m)
        : arm(m), friction(m.dof()), d(m.dof()), r(m.dof()), qdd(m.dof()), f(m.dof()), slope(m.dof()), modes(m.dof()) {}
    model::ArmWorkspace arm;
    model::StickSlip::Workspace friction;
    model::ArmDerivativeWorkspace d;
    Eigen::VectorXd r, qdd, f, slope;
    Eigen::VectorXi modes;
  };
  int n() const { return model_->dof(); }
  void accelerations(const Context& ctx, const int* modes, Work& w) const;
  void torque_before_friction(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                              const Eigen::Ref<const Eigen::VectorXd>& tau, model::ArmWorkspace& arm,
                              Eigen::Ref<Eigen::VectorXd> r) const;
  const int* modes_of(const Context& ctx, Work& w) const;
  // What accelerations() computes for the paper's two-link model when no joint can stick
  // (no modes) and the Coulomb law is not tanh: the same operations in the same order (the
  // same bits) on fixed-size storage, with no workspace and no virtual call. It is the
  // right-hand side of every two-link run without stick-slip friction, where the general
  // path's dynamic-size Eigen expressions cost more than the maths (one figure-5 RHS
  // evaluation: bench/README, section 1).
  void free_accelerations2(const Context& ctx, double* qdd) const;
  void calc_y(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  void calc_qd(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  void calc_x(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  void calc_qdd(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;

  std::unique_ptr<model::RigidArmModel> model_;
  const model::TwoLinkModel* two_link_ = nullptr;  // model_ when it is the two-link model and
                                                   // free_accelerations2 applies
  model::StickSlip friction_model_;
  Friction friction_;
  double v_eps_;
  int n_friction_zc_ = 0;         // zero crossings of the stick-slip law (first)
  std::vector<int> limit_joint_;  // then one per watched limit: its joint ...
  std::vector<int> limit_side_;   // ... and side (-1 lower, +1 upper)
  int u_, b_;
  ScratchIndex<Work> work_;
};

}  // namespace blocksim::blocks
