#include "blocks/arm/nmpc_law.hpp"

namespace blocksim::blocks {

NmpcLaw::NmpcLaw(const Settings& s) : ArmLawBlock(s.model, true, true) {
  model::nmpc_gains(s.gains, n(), K1_, K2_);
  declare_output("u", n(), "n");
}

void NmpcLaw::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> u) const {
  calc_computed_torque(ctx, K1_, K2_, u);
}

void NmpcLaw::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  calc_computed_torque_jacobian(ctx, K1_, K2_, J);
}

BlockType NmpcLaw::type() {
  ParamList<Settings> p;
  p.add_group(&Settings::gains, model::nmpc_gain_params());
  p.add(&Settings::model, model::nominal_model_param());
  return make_block_type<NmpcLaw>("nmpc_law", "NMPC law (30)/(36)/(57): K1 = 10/(3 tau_r^2), K2 = 5/(2 tau_r)",
                                  std::move(p), BlockRole::controller);
}

}  // namespace blocksim::blocks
