#include "blocks/arm/two_link_arm.hpp"

namespace blocksim::blocks {

// RigidArm reads its settings where they are, so a rejected q0 or Fc is named by this
// block's parameter list (the addresses are those of `s`).
TwoLinkArm::TwoLinkArm(const Settings& s) : RigidArm(s, std::make_unique<model::TwoLinkModel>(s.arm)) {}

BlockType TwoLinkArm::type() {
  ParamList<Settings> p;
  p.add_group(&Settings::arm, model::two_link_param_list());
  p.add(&Settings::q0, ParamSpec::vector("q0", 0.0, "initial joint angles [rad]"));
  p.add(&Settings::qd0, ParamSpec::vector("qd0", 0.0, "initial joint velocities [rad/s]"));
  p.add(&Settings::Fc, ParamSpec::vector("Fc", 0.0, "Coulomb friction per joint [N m]").nonnegative());
  p.add(&Settings::Fv, ParamSpec::vector("Fv", 0.0, "viscous friction per joint [N m s/rad]").nonnegative());
  p.add(&Settings::friction,
        ParamSpec::string("friction", "stick_slip", {"stick_slip", "tanh", "sign"},
                          "Coulomb law: stick-slip with events, smooth tanh(qd / v_eps), or a blind sign(qd)"));
  p.add(&Settings::v_eps, ParamSpec::number("v_eps", 1e-3, "velocity scale of the tanh law [rad/s]").positive());
  return make_block_type<TwoLinkArm>("two_link_arm", "two-link rigid arm plant (paper sec. 7) with optional friction",
                                     std::move(p), BlockRole::plant);
}

}  // namespace blocksim::blocks
