// The computed-torque law of the paper, in its two forms: one law whose gains come from a
// policy.
//   inputs:  q, qd (n) position and velocity (measured, or the observer's estimates: eq. 57)
//            yr, yrd, yrdd (n) reference; eta (n, optional) uncertainty estimate
//   outputs: u (n) torque, direct feedthrough from every input. No states.
//
//   u = D0(q) (v + D0(q)^-1 (C0(q, qd) qd + G0(q))) - eta                     (eq. 15)
//   v = yrdd - K2 (qd - yrd) - K1 (q - yr)                                    (eq. 16)
//
// feedback_linearization_law: K1 = diag(k1i), K2 = diag(k2i) given (pole placement), so
//   that e'' + K2 e' + K1 e = 0 with the exact model                          (eq. 17)
// nmpc_law: the analytic Taylor-expansion NMPC law, the same u with
//   K1 = 10 / (3 tau_r^2), K2 = 5 / (2 tau_r)                (eq. 29-30, 36, 57)
#pragma once

#include "blocks/arm/arm_law.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class ComputedTorqueLaw : public model::ArmLawBlock {
 public:
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  bool has_jacobian() const override { return model_->has_derivatives(); }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  const Eigen::VectorXd& K1() const { return K1_; }
  const Eigen::VectorXd& K2() const { return K2_; }

 protected:
  explicit ComputedTorqueLaw(const nlohmann::json& model);
  Eigen::VectorXd K1_, K2_;
};

// The law with its gains from `Gains`: Gains::Settings (the gain parameters),
// Gains::params() (their declarations), Gains::gains(settings, n, K1, K2), and the block
// type's name and description.
template <class Gains>
class ComputedTorqueLawWith final : public ComputedTorqueLaw {
 public:
  struct Settings {
    typename Gains::Settings gains;
    nlohmann::json model;
  };
  explicit ComputedTorqueLawWith(const Settings& s) : ComputedTorqueLaw(s.model) {
    Gains::gains(s.gains, n(), K1_, K2_);
  }
  static BlockType type() {
    ParamList<Settings> p;
    p.add_group(&Settings::gains, Gains::params());
    p.add(&Settings::model, model::nominal_model_param());
    return make_block_type<ComputedTorqueLawWith>(Gains::kName, Gains::kDescription, std::move(p),
                                                  BlockRole::controller);
  }
};

// Gains given per joint (pole placement): feedback_linearization_law.
struct PolePlacementGains {
  struct Settings {
    Eigen::VectorXd K1, K2;
  };
  static constexpr const char* kName = "feedback_linearization_law";
  static constexpr const char* kDescription = "feedback linearization (15)+(16) with diagonal gains K1, K2";
  static ParamList<Settings> params();
  static void gains(const Settings& s, int n, Eigen::VectorXd& K1, Eigen::VectorXd& K2);
};

// Gains from the prediction time tau_r (or given): nmpc_law.
struct PredictionTimeGains {
  using Settings = model::NmpcGains;
  static constexpr const char* kName = "nmpc_law";
  static constexpr const char* kDescription = "NMPC law (30)/(36)/(57): K1 = 10/(3 tau_r^2), K2 = 5/(2 tau_r)";
  static ParamList<Settings> params() { return model::nmpc_gain_params(); }
  static void gains(const Settings& s, int n, Eigen::VectorXd& K1, Eigen::VectorXd& K2) {
    model::nmpc_gains(s, n, K1, K2);
  }
};

using FeedbackLinearizationLaw = ComputedTorqueLawWith<PolePlacementGains>;
using NmpcLaw = ComputedTorqueLawWith<PredictionTimeGains>;

}  // namespace blocksim::blocks
