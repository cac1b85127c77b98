// uncertainty_estimator_49: the estimator derived from the model control law, with
// integral action.
//   inputs:  q, qd (n) position and velocity (the observer's estimates in eq. 58, or
//            measured: the wiring decides); yr, yrd (n) reference
//   outputs: eta_hat (n), direct feedthrough from q, qd, yr, yrd
//   states:  z = integral of e (n), zero initially
//
//   eta_hat = L (e' + K2 e + K1 integral(e) dt),  e = q - yr, e' = qd - yrd  (eq. 49, 58)
//   L = l I; K1, K2 from tau_r as in the NMPC law, or given.
#pragma once

#include "blocks/model/arm_law.hpp"
#include "framework/registry.hpp"

namespace blocksim::blocks {

class UncertaintyEstimator49 final : public model::ArmLawBlock {
 public:
  struct Settings {
    Eigen::VectorXd L;
    model::NmpcGains gains;
    nlohmann::json model;
  };
  explicit UncertaintyEstimator49(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  Eigen::VectorXd L_, K1_, K2_;
};

}  // namespace blocksim::blocks
