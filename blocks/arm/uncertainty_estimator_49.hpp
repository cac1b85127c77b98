// uncertainty_estimator_49: the estimator derived from the model control law, with
// integral action.
//   inputs:  q, qd (n) position and velocity (the observer's estimates in eq. 58, or
//            measured: the wiring decides); yr, yrd (n) reference
//   outputs: eta_hat (n), direct feedthrough from q, qd, yr, yrd
//   states:  z = integral of e (n), zero initially
//
//   eta_hat = L (e' + K2 e + K1 integral(e) dt),  e = q - yr, e' = qd - yrd  (eq. 49, 58)
//   L = l I; K1, K2 from tau_r as in the NMPC law, or given.
//   "gain": "inertia" makes it eta_hat = D0(q) L (...): the paper's L is a torque gain, whose
//   loop through the law runs at D0^-1 L, 1e6 1/s on a light wrist; scaled by the nominal
//   inertia it runs at L whatever the arm (README, "Arms from URDF").
#pragma once

#include "blocks/arm/arm_law.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class UncertaintyEstimator49 final : public model::ArmLawBlock {
 public:
  struct Settings {
    Eigen::VectorXd L;
    model::NmpcGains gains;
    nlohmann::json model;
    std::string gain;
  };
  explicit UncertaintyEstimator49(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  bool has_jacobian() const override { return !inertia_ || model_->has_derivatives(); }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  // w = L ((qd - yrd) + K2 (q - yr) + K1 z): estimate (49) itself, a torque; with the
  // inertia gain the output is D0(q) w.
  void torque_estimate(const Context& ctx, Eigen::Ref<Eigen::VectorXd> w) const;
  Eigen::VectorXd L_, K1_, K2_;
  bool inertia_;
};

}  // namespace blocksim::blocks
