#include "blocks/arm/feedback_linearization_law.hpp"

namespace blocksim::blocks {

FeedbackLinearizationLaw::FeedbackLinearizationLaw(const Settings& s) : ArmLawBlock(s.model, true, true) {
  K1_ = broadcast(s.K1, n(), "one per joint of the model");
  K2_ = broadcast(s.K2, n(), "one per joint of the model");
  declare_output("u", n(), "n");
}

void FeedbackLinearizationLaw::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> u) const {
  calc_computed_torque(ctx, K1_, K2_, u);
}

void FeedbackLinearizationLaw::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  calc_computed_torque_jacobian(ctx, K1_, K2_, J);
}

BlockType FeedbackLinearizationLaw::type() {
  ParamList<Settings> p;
  p.add(&Settings::K1, ParamSpec::vector("K1", 400.0, "position gains k1i (number or per joint) [1/s^2]").positive());
  p.add(&Settings::K2, ParamSpec::vector("K2", 40.0, "velocity gains k2i (number or per joint) [1/s]").positive());
  p.add(&Settings::model, model::nominal_model_param());
  return make_block_type<FeedbackLinearizationLaw>(
      "feedback_linearization_law", "feedback linearization (15)+(16) with diagonal gains K1, K2", std::move(p),
      BlockRole::controller);
}

}  // namespace blocksim::blocks
