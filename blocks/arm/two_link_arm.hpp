// two_link_arm: the plant of the paper's section 7, with optional joint friction: rigid_arm
// with the paper's two-link model, its parameters m1 ... g given at the top level of the
// block's params instead of in a "model" object.
//
//   inputs:  u  (2) applied torque [N m]          -- no feedthrough
//            b  (2) disturbance torque [N m]      -- optional (zeros), no feedthrough
//   outputs: y  (2) joint angles q [rad]
//            qd (2) joint velocities [rad/s]
//            x  (4) full state [q; qd]
//            qdd (2) joint accelerations [rad/s^2] (reads u and b directly)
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

#include "blocks/arm/model/two_link_model.hpp"
#include "blocks/arm/rigid_arm.hpp"

namespace blocksim::blocks {

class TwoLinkArm final : public RigidArm {
 public:
  struct Settings : RigidArm::Settings {
    model::TwoLinkParams arm;
  };
  explicit TwoLinkArm(const Settings& s);
  static BlockType type();
};

}  // namespace blocksim::blocks
