// high_gain_observer: estimates joint positions and velocities from measured positions.
//   inputs:  y (n) measured joint angles; u (n) applied torque (after saturation);
//            eta (n, optional) uncertainty estimate, zeros when unconnected
//   outputs: xh1 (n) estimated position, xh2 (n) estimated velocity, xh (2n) both;
//            no direct feedthrough
//   states:  xh1 (n), xh2 (n); initial value x_hat0
//
//   xh1' = xh2 + H1 (y - xh1)
//   xh2' = f(xh1, xh2) + g(xh1) u + g(xh1) eta + H2 (y - xh1)                     (eq. 52)
//   f = -D0(xh1)^-1 (C0(xh1, xh2) xh2 + G0(xh1)), g = D0(xh1)^-1                  (eq. 53)
//   H1 = h1 I, H2 = h2 I; or h1 = gamma1 / eps, h2 = gamma2 / eps^2 when eps > 0 (eq. 56)
//   Error poles: roots of s^2 + h1 s + h2 (|s| = 1e4 for h1 = 1e4, h2 = 1e8).
#pragma once

#include "blocks/arm/model/rigid_arm_model.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class HighGainObserver final : public LeafBlock<HighGainObserver> {
 public:
  struct Settings {
    Given<double> h1, h2;
    double gamma1, gamma2, eps;
    Eigen::VectorXd x_hat0;
    nlohmann::json model;
  };
  explicit HighGainObserver(const Settings& s);
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  bool has_jacobian() const override { return model_->has_derivatives(); }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();
  double h1() const { return h1_; }
  double h2() const { return h2_; }

 private:
  std::unique_ptr<model::RigidArmModel> model_;
  double h1_, h2_;
  void calc_xh1(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  void calc_xh2(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  void calc_xh(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  int y_, u_, eta_;
  ScratchIndex<model::ArmWorkspace> ws_;
  ScratchIndex<model::ArmEvalMemo> memo_;  // shared with a law of the same model
  struct Work {                            // per run, for calc_jacobian
    explicit Work(int n) : d(n), qdd(n) {}
    model::ArmDerivativeWorkspace d;
    Eigen::VectorXd qdd, no_friction;
  };
  ScratchIndex<Work> dws_;
};

}  // namespace blocksim::blocks
