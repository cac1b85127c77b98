// feedback_linearization_law: input-output linearization with pole placement.
//   inputs:  q, qd, yr, yrd, yrdd (n); eta (n, optional)
//   outputs: u (n), direct feedthrough from every input. No states.
//
//   u = D0(q) (v + D0(q)^-1 (C0(q, qd) qd + G0(q))) - eta                     (eq. 15)
//   v = yrdd - K2 (qd - yrd) - K1 (q - yr),  K1 = diag(k1i), K2 = diag(k2i)   (eq. 16)
//   so that e'' + K2 e' + K1 e = 0 with the exact model                       (eq. 17)
#pragma once

#include "blocks/arm/arm_law.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class FeedbackLinearizationLaw final : public model::ArmLawBlock {
 public:
  struct Settings {
    Eigen::VectorXd K1, K2;
    nlohmann::json model;
  };
  explicit FeedbackLinearizationLaw(const Settings& s);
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
