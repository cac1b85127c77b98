// Shared plumbing of the joint-space control laws and estimators: the nominal arm model
// (parameter "model"), its workspace, and the tracking-error ports they all read.
#pragma once

#include <memory>

#include "blocks/arm/model/rigid_arm_model.hpp"
#include "framework/core/block.hpp"
#include "framework/core/param_list.hpp"

namespace blocksim::model {

// The "model" parameter: the nominal model used inside a controller or an observer.
ParamSpec nominal_model_param();

// The prediction-time parameter and optional explicit gains shared by the NMPC law and
// estimators (45), (49): K1 = 10 / (3 tau_r^2), K2 = 5 / (2 tau_r) (eq. 29-30) unless
// K1, K2 > 0 are given.
struct NmpcGains {
  double tau_r = 1e-3;
  std::optional<Eigen::VectorXd> K1, K2;
};
ParamList<NmpcGains> nmpc_gain_params();
void nmpc_gains(const NmpcGains& g, int n, Eigen::VectorXd& K1, Eigen::VectorXd& K2);

// u = D0(q) (yrdd - K2 (qd - yrd) - K1 (q - yr)) + C0(q, qd) qd + G0(q) - eta
// Law (15)+(16) with the uncertainty estimate of (36); with K1, K2 from tau_r it is (30).
void computed_torque(const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q,
                     const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& yr,
                     const Eigen::Ref<const Eigen::VectorXd>& yrd, const Eigen::Ref<const Eigen::VectorXd>& yrdd,
                     const Eigen::Ref<const Eigen::VectorXd>& eta, const Eigen::VectorXd& K1, const Eigen::VectorXd& K2,
                     ArmWorkspace& ws, Eigen::Ref<Eigen::VectorXd> u);

// Partial derivatives of computed_torque's u with respect to q, qd, yr, yrd, yrdd (eta: -I,
// left to the caller), for the laws' Jacobians. Needs m.has_derivatives().
void computed_torque_derivatives(
    const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
    const Eigen::Ref<const Eigen::VectorXd>& yr, const Eigen::Ref<const Eigen::VectorXd>& yrd,
    const Eigen::Ref<const Eigen::VectorXd>& yrdd, const Eigen::VectorXd& K1, const Eigen::VectorXd& K2,
    ArmWorkspace& ws, ArmDerivativeWorkspace& w, Eigen::Ref<Eigen::MatrixXd> du_dq, Eigen::Ref<Eigen::MatrixXd> du_dqd,
    Eigen::Ref<Eigen::MatrixXd> du_dyr, Eigen::Ref<Eigen::MatrixXd> du_dyrd, Eigen::Ref<Eigen::MatrixXd> du_dyrdd);

// Base of the blocks that read the tracking error: declares the inputs
//   q, qd (n): position and velocity (measured or estimated: the wiring decides)
//   yr, yrd, yrdd (n): reference and derivatives (yrdd only when `with_yrdd`)
//   eta (n, optional): uncertainty estimate, zeros when unconnected (only when `with_eta`)
class ArmLawBlock : public Block {
 protected:
  // `model` is the block's settings member of the "model" parameter.
  ArmLawBlock(const nlohmann::json& model, bool with_yrdd, bool with_eta);
  int n() const { return model_->dof(); }
  // This run's workspace of the model, its memo linked (the one the blocks of the same
  // model share).
  ArmWorkspace& workspace(const Context& ctx) const { return with_memo(ctx.scratch(ws_), ctx.scratch(memo_)); }
  // computed_torque and its derivatives at the context's inputs, for the laws built on it.
  void calc_computed_torque(const Context& ctx, const Eigen::VectorXd& K1, const Eigen::VectorXd& K2,
                            Eigen::Ref<Eigen::VectorXd> u) const;
  void calc_computed_torque_jacobian(const Context& ctx, const Eigen::VectorXd& K1, const Eigen::VectorXd& K2,
                                     const BlockJacobian& J) const;
  std::unique_ptr<RigidArmModel> model_;
  ScratchIndex<ArmWorkspace> ws_;             // the model's workspace, one per run
  ScratchIndex<ArmDerivativeWorkspace> dws_;  // its derivatives' workspace, one per run
  ScratchIndex<ArmEvalMemo> memo_;            // shared with the blocks of the same model
  int q_ = -1, qd_ = -1, yr_ = -1, yrd_ = -1, yrdd_ = -1, eta_ = -1;
};

}  // namespace blocksim::model
