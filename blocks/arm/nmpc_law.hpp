// nmpc_law: the analytic Taylor-expansion NMPC law with uncertainty compensation.
//   inputs:  q, qd (n) position and velocity (measured, or the observer's estimates: eq. 57)
//            yr, yrd, yrdd (n) reference; eta (n, optional) uncertainty estimate
//   outputs: u (n) torque, direct feedthrough from every input. No states.
//
//   u = -D0(q) { K1 (q - yr) + K2 (qd - yrd) - D0(q)^-1 (C0(q, qd) qd + G0(q)) - yrdd } - eta
//                                                                   (eq. 30, 36, 57)
//   K1 = 10 / (3 tau_r^2), K2 = 5 / (2 tau_r)                        (eq. 29-30)
#pragma once

#include "blocks/arm/arm_law.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class NmpcLaw final : public model::ArmLawBlock {
 public:
  struct Settings {
    model::NmpcGains gains;
    nlohmann::json model;
  };
  explicit NmpcLaw(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  bool has_jacobian() const override { return model_->has_derivatives(); }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();
  const Eigen::VectorXd& K1() const { return K1_; }
  const Eigen::VectorXd& K2() const { return K2_; }

 private:
  Eigen::VectorXd K1_, K2_;
};

}  // namespace blocksim::blocks
