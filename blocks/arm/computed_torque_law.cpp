#include "blocks/arm/computed_torque_law.hpp"

namespace blocksim::blocks {

ComputedTorqueLaw::ComputedTorqueLaw(const nlohmann::json& model) : ArmLawBlock(model, true, true) {
  declare_output("u", n(), "n");
}

void ComputedTorqueLaw::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> u) const {
  calc_computed_torque(ctx, K1_, K2_, u);
}

void ComputedTorqueLaw::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  calc_computed_torque_jacobian(ctx, K1_, K2_, J);
}

ParamList<PolePlacementGains::Settings> PolePlacementGains::params() {
  ParamList<Settings> p;
  p.add(&Settings::K1, ParamSpec::vector("K1", 400.0, "position gains k1i (number or per joint) [1/s^2]").positive());
  p.add(&Settings::K2, ParamSpec::vector("K2", 40.0, "velocity gains k2i (number or per joint) [1/s]").positive());
  return p;
}

void PolePlacementGains::gains(const Settings& s, int n, Eigen::VectorXd& K1, Eigen::VectorXd& K2) {
  K1 = broadcast(s.K1, n, "one per joint of the model");
  K2 = broadcast(s.K2, n, "one per joint of the model");
}

}  // namespace blocksim::blocks
