// rigid_arm: the plant of any serial arm behind the RigidArmModel interface (a URDF arm, or
// the paper's two-link arm), n joints, with optional joint friction.
//
//   inputs:  u  (n) applied torque [N m or N]     -- no feedthrough
//            b  (n) disturbance torque            -- optional (zeros), no feedthrough
//   outputs: y  (n) joint positions q
//            qd (n) joint velocities
//            x  (2n) full state [q; qd]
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
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class RigidArm final : public LeafBlock<RigidArm> {
 public:
  struct Settings {
    nlohmann::json model;
    Eigen::VectorXd q0, qd0, Fc, Fv;
    std::string friction, position_limits;
    double v_eps;
  };
  explicit RigidArm(const Settings& s);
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
  void calc_y(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  void calc_qd(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  void calc_x(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;

  std::unique_ptr<model::RigidArmModel> model_;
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
