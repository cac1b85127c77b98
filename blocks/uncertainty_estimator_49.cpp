#include "blocks/uncertainty_estimator_49.hpp"

namespace blocksim::blocks {

UncertaintyEstimator49::UncertaintyEstimator49(const Settings& s) : ArmLawBlock(s.model, false, false) {
  L_ = broadcast(s.L, n(), "one per joint of the model");
  model::nmpc_gains(s.gains, n(), K1_, K2_);
  declare_output("eta_hat", n(), "n");
  declare_state(Eigen::VectorXd::Zero(n()));
  const SparsityPattern diag = diagonal_pattern(n());
  declare_sparsity(JacobianPart::dxdot_du(q_), diag);
  declare_sparsity(JacobianPart::dxdot_du(yr_), diag);
  declare_sparsity(JacobianPart::dy_dx(0), diag);
  for (int in : {q_, qd_, yr_, yrd_}) declare_sparsity(JacobianPart::dy_du(0, in), diag);
}

void UncertaintyEstimator49::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const auto z = ctx.state();
  y = L_.cwiseProduct((ctx.input(qd_) - ctx.input(yrd_)) + K2_.cwiseProduct(ctx.input(q_) - ctx.input(yr_)) +
                      K1_.cwiseProduct(z));
}

void UncertaintyEstimator49::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  xdot = ctx.input(q_) - ctx.input(yr_);
}

// Linear in everything: z' = q - yr, eta_hat = L ((qd - yrd) + K2 (q - yr) + K1 z).
void UncertaintyEstimator49::calc_jacobian(const Context&, const BlockJacobian& J) const {
  J.values(JacobianPart::dxdot_du(q_)).setOnes();
  J.values(JacobianPart::dxdot_du(yr_)).setConstant(-1.0);
  J.values(JacobianPart::dy_dx(0)) = L_.cwiseProduct(K1_);
  J.values(JacobianPart::dy_du(0, q_)) = L_.cwiseProduct(K2_);
  J.values(JacobianPart::dy_du(0, yr_)) = -L_.cwiseProduct(K2_);
  J.values(JacobianPart::dy_du(0, qd_)) = L_;
  J.values(JacobianPart::dy_du(0, yrd_)) = -L_;
}

BlockType UncertaintyEstimator49::type() {
  ParamList<Settings> p;
  p.add(&Settings::L, ParamSpec::vector("L", 100.0, "gain L = l I (number or per joint)").positive());
  p.add_group(&Settings::gains, model::nmpc_gain_params());
  p.add(&Settings::model, model::nominal_model_param());
  return make_block_type<UncertaintyEstimator49>(
      "uncertainty_estimator_49", "uncertainty estimator (49)/(58) with integral action", std::move(p),
      BlockRole::estimator);
}

}  // namespace blocksim::blocks
