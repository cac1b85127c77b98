// two_link_arm: the plant of the paper's section 7, with optional joint friction.
//
//   inputs:  u  (2) applied torque [N m]          -- no feedthrough
//            b  (2) disturbance torque [N m]      -- optional (zeros), no feedthrough
//   outputs: y  (2) joint angles q [rad]
//            qd (2) joint velocities [rad/s]
//            x  (4) full state [q; qd]
//   states:  q (2), qd (2); initial values q0, qd0
//
//   D(q) qdd + C(q, qd) qd + G(q) + Fr(qd) = u + b                        (eq. 3)
//   Fr = Fc sign(qd) + Fv qd
//
// The parameters m1 ... g are the plant's (true) parameters; they default to the nominal
// values. The Coulomb term has three models (`friction`):
//   "stick_slip" (default): Karnopp-style. One mode per joint: sliding forward (+1),
//       backward (-1) or stuck (0). Sliding: Fr_i = Fc_i m_i + Fv_i qd_i, and the velocity's
//       zero crossing is an event. At it (and at the start) the joint sticks when the
//       friction torque f_i needed to hold it (the joint's row of D qdd = u + b - C qd - G
//       - Fr with qdd_i = 0) is within +-Fc_i: qd_i is reset to 0 and held there, f_i
//       watched by the zero crossings f_i -+ Fc_i (breakaway, then it slides in the
//       direction of f_i). A joint that cannot stick reverses without chattering.
//   "tanh": the smooth Fc tanh(qd / v_eps), no events (for comparison).
//   "sign": sign(qd) evaluated blindly, no events (to show why events are needed).
#pragma once

#include "blocks/arm/model/stick_slip.hpp"
#include "blocks/arm/model/two_link_model.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class TwoLinkArm final : public LeafBlock<TwoLinkArm> {
 public:
  struct Settings {
    model::TwoLinkParams arm;
    Eigen::VectorXd q0, qd0, Fc, Fv;
    std::string friction;
    double v_eps;
  };
  explicit TwoLinkArm(const Settings& s);
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();
  const model::TwoLinkModel& arm() const { return model_; }

 private:
  enum class Friction { StickSlip, Tanh, Sign };
  struct Work {  // per run
    Work() : arm(2), friction(2), d(2), r(2), qdd(2), f(2), slope(2) {}
    model::ArmWorkspace arm;
    model::StickSlip::Workspace friction;
    model::ArmDerivativeWorkspace d;
    Eigen::VectorXd r, qdd, f, slope;
  };
  // qdd at the context's state and inputs under `modes` (D, r, qdd, f into w).
  void accelerations(const Context& ctx, const int* modes, Work& w) const;
  // What accelerations() computes when no joint can stick (no modes) and the Coulomb law is
  // not tanh: the same operations in the same order (the same bits) on fixed-size storage,
  // with no workspace. It is the right-hand side of every run without stick-slip friction,
  // where the general path's dynamic-size Eigen expressions cost more than the maths.
  void free_accelerations(const Context& ctx, double* qdd) const;
  // r = u + b - C qd - G (and the tanh friction) at (q, qd); D into arm.D.
  void torque_before_friction(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                              const Eigen::Vector2d& tau, model::ArmWorkspace& arm,
                              Eigen::Ref<Eigen::VectorXd> r) const;
  const int* modes_of(const Context& ctx, int* buf) const;

  model::TwoLinkModel model_;
  model::StickSlip friction_model_;
  Friction friction_;
  double v_eps_;
  void calc_y(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  void calc_qd(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  void calc_x(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  int u_, b_;
  ScratchIndex<Work> work_;
};

}  // namespace blocksim::blocks
