#include "blocks/uncertainty_estimator_49.hpp"

namespace blocksim::blocks {

UncertaintyEstimator49::UncertaintyEstimator49(const Params& p) : ArmLawBlock(p, false, false) {
  L_ = p.vector_of_size("L", n(), "one per joint of the model");
  model::nmpc_gains(p, n(), K1_, K2_);
  declare_output("eta_hat", n(), "n");
  declare_state(Eigen::VectorXd::Zero(n()));
}

void UncertaintyEstimator49::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const auto z = ctx.state();
  y = L_.cwiseProduct((ctx.input(qd_) - ctx.input(yrd_)) + K2_.cwiseProduct(ctx.input(q_) - ctx.input(yr_)) +
                      K1_.cwiseProduct(z));
}

void UncertaintyEstimator49::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  xdot = ctx.input(q_) - ctx.input(yr_);
}

BlockType UncertaintyEstimator49::type() {
  std::vector<ParamSpec> specs = {ParamSpec::vector("L", 100.0, "gain L = l I (number or per joint)").positive()};
  for (auto& s : model::nmpc_gain_params()) specs.push_back(s);
  specs.push_back(model::nominal_model_param());
  return make_block_type<UncertaintyEstimator49>(
      "uncertainty_estimator_49", "uncertainty estimator (49)/(58) with integral action",
      std::move(specs),
      BlockRole::estimator);
}

}  // namespace blocksim::blocks
