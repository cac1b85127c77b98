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
//   Fr = Fc sign(qd) + Fv qd   ("sign"), or Fc tanh(qd / v_eps) + Fv qd ("tanh")
//
// The parameters m1 ... g are the plant's (true) parameters; they default to the nominal
// values. sign(0) = 0 here; events and sticking for sign() belong to the discontinuities work.
#pragma once

#include "blocks/model/two_link_model.hpp"
#include "framework/registry.hpp"

namespace blocksim::blocks {

class TwoLinkArm final : public Block {
 public:
  explicit TwoLinkArm(const Params& p);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  static BlockType type();
  const model::TwoLinkModel& arm() const { return model_; }

 private:
  model::TwoLinkModel model_;
  Eigen::Vector2d fc_, fv_;
  bool smooth_;
  double v_eps_;
  int u_, b_, y_, qd_, x_;
  mutable model::ArmWorkspace ws_{2};
  mutable Eigen::Vector2d tau_;
};

}  // namespace blocksim::blocks
