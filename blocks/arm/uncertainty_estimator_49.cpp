#include "blocks/arm/uncertainty_estimator_49.hpp"

namespace blocksim::blocks {

UncertaintyEstimator49::UncertaintyEstimator49(const Settings& s)
    : ArmLawBlock(s.model, false, false), inertia_(s.gain == "inertia") {
  L_ = broadcast(s.L, n(), "one per joint of the model");
  model::nmpc_gains(s.gains, n(), K1_, K2_);
  declare_output("eta_hat", n(), "n");
  declare_state(Eigen::VectorXd::Zero(n()));
  const SparsityPattern diag = diagonal_pattern(n());
  declare_sparsity(JacobianPart::dxdot_du(q_), diag);
  declare_sparsity(JacobianPart::dxdot_du(yr_), diag);
  if (!inertia_) {  // D0(q) couples every joint otherwise: dense
    declare_sparsity(JacobianPart::dy_dx(0), diag);
    for (int in : {q_, qd_, yr_, yrd_}) declare_sparsity(JacobianPart::dy_du(0, in), diag);
  }
}

void UncertaintyEstimator49::torque_estimate(const Context& ctx, Eigen::Ref<Eigen::VectorXd> w) const {
  w = L_.cwiseProduct((ctx.input(qd_) - ctx.input(yrd_)) + K2_.cwiseProduct(ctx.input(q_) - ctx.input(yr_)) +
                      K1_.cwiseProduct(ctx.state()));
}

void UncertaintyEstimator49::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  if (!inertia_) {
    torque_estimate(ctx, y);
    return;
  }
  model::ArmWorkspace& ws = ctx.scratch(ws_);
  torque_estimate(ctx, ws.tmp);
  model_->inertia(ctx.input(q_), ws.D, ws.scratch.get());
  y.noalias() = ws.D * ws.tmp;
}

void UncertaintyEstimator49::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  xdot = ctx.input(q_) - ctx.input(yr_);
}

// Linear in everything: z' = q - yr, eta_hat = L ((qd - yrd) + K2 (q - yr) + K1 z); with the
// inertia gain eta_hat = D0(q) w, w that vector, and d eta_hat = D0 dw + (dD0/dq_k w) dq_k.
void UncertaintyEstimator49::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  J.values(JacobianPart::dxdot_du(q_)).setOnes();
  J.values(JacobianPart::dxdot_du(yr_)).setConstant(-1.0);
  if (inertia_) {
    model::ArmWorkspace& ws = ctx.scratch(ws_);
    model::ArmDerivativeWorkspace& d = ctx.scratch(dws_);
    const auto q = ctx.input(q_);
    torque_estimate(ctx, ws.tmp);
    model_->inertia(q, ws.D, ws.scratch.get());
    J.dy_dx(0) = ws.D * L_.cwiseProduct(K1_).asDiagonal();
    J.dy_du(0, qd_) = ws.D * L_.asDiagonal();
    J.dy_du(0, yrd_) = -(ws.D * L_.asDiagonal());
    J.dy_du(0, yr_) = -(ws.D * L_.cwiseProduct(K2_).asDiagonal());
    auto dq = J.dy_du(0, q_);
    dq = ws.D * L_.cwiseProduct(K2_).asDiagonal();
    for (Eigen::Index k = 0; k < n(); ++k) {
      model_->inertia_derivative(q, static_cast<int>(k), d.dD);
      dq.col(k).noalias() += d.dD * ws.tmp;
    }
    return;
  }
  J.values(JacobianPart::dy_dx(0)) = L_.cwiseProduct(K1_);
  J.values(JacobianPart::dy_du(0, q_)) = L_.cwiseProduct(K2_);
  J.values(JacobianPart::dy_du(0, yr_)) = -L_.cwiseProduct(K2_);
  J.values(JacobianPart::dy_du(0, qd_)) = L_;
  J.values(JacobianPart::dy_du(0, yrd_)) = -L_;
}

BlockType UncertaintyEstimator49::type() {
  ParamList<Settings> p;
  p.add(&Settings::L, ParamSpec::vector("L", 100.0, "gain L = l I (number or per joint)").positive());
  p.add(&Settings::gain, ParamSpec::string("gain", "torque", {"torque", "inertia"},
                                           "torque: eta_hat = L (...) as in (49); inertia: eta_hat = D0(q) L (...), "
                                           "L in 1/s whatever the arm's inertia (README, \"Arms from URDF\")"));
  p.add_group(&Settings::gains, model::nmpc_gain_params());
  p.add(&Settings::model, model::nominal_model_param());
  return make_block_type<UncertaintyEstimator49>("uncertainty_estimator_49",
                                                 "uncertainty estimator (49)/(58) with integral action", std::move(p),
                                                 BlockRole::estimator);
}

}  // namespace blocksim::blocks
