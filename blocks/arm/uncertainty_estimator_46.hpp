// uncertainty_estimator_46: the differential estimator from the model (eq. 46), and with the
// observer's estimates (eq. 61): the wiring decides.
//   inputs:  q, qd (n) where D0, C0 and G0 are evaluated: the measured states (46) or the
//            observer's estimates (61); yd (n) the velocity C0 multiplies, ydd (n) the
//            acceleration (measured in both: the plant's qdd, an ideal accelerometer, or a
//            filtered derivative); u (n) the torque applied
//   outputs: eta_hat (n), no direct feedthrough (it is the state)
//   states:  eta_hat (n), zero initially
//
//   eta_hat' = L (ydd + D0(q)^-1 (C0(q, qd) yd + G0(q) - u - eta_hat))        (46), (61)
//            = L D0^-1 (eta - eta_hat), eta = D0 ydd + C0 yd + G0 - u the uncertainty.
//   C0(q, qd) yd is the Coriolis matrix of the Christoffel symbols applied to yd: the
//   symmetric bilinear form of h(q, v) - G(q) = C0(q, v) v, so
//   C0(q, qd) yd = (h(q, qd + yd) - h(q, qd - yd)) / 4 (h(q, qd) itself when yd = qd).
//   With law (30) on the measured states and the exact acceleration, (46) integrates to
//   (49) (the paper's (48)): the same eta_hat from the same start.
//   No analytic partial derivatives (the engine differences the block).
#pragma once

#include <memory>

#include "blocks/arm/model/rigid_arm_model.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class UncertaintyEstimator46 final : public Block {
 public:
  struct Settings {
    Eigen::VectorXd L;
    nlohmann::json model;
  };
  explicit UncertaintyEstimator46(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  static BlockType type();

 private:
  struct Work {
    explicit Work(const model::RigidArmModel& m)
        : arm(m), v(m.dof()), h_plus(m.dof()), h_minus(m.dof()), g(m.dof()), r(m.dof()) {}
    model::ArmWorkspace arm;
    Eigen::VectorXd v, h_plus, h_minus, g, r;
  };
  std::unique_ptr<model::RigidArmModel> model_;
  Eigen::VectorXd L_;
  int q_, qd_, yd_, ydd_, u_;
  ScratchIndex<Work> work_;
};

}  // namespace blocksim::blocks
