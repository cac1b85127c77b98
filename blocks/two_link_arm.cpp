#include "blocks/two_link_arm.hpp"

#include <cmath>

namespace blocksim::blocks {

namespace {
Eigen::Vector2d per_joint(const Params& p, const char* name) {
  Eigen::VectorXd v = p.vector(name);
  if (v.size() == 1) return Eigen::Vector2d::Constant(v[0]);
  if (v.size() != 2) Params::fail(name, std::string(name) + " must have 1 or 2 elements, got " +
                                            std::to_string(v.size()));
  return v;
}
}  // namespace

TwoLinkArm::TwoLinkArm(const Params& p)
    : model_(model::two_link_params_from(p)),
      fc_(per_joint(p, "Fc")),
      fv_(per_joint(p, "Fv")),
      smooth_(p.string("friction") == "tanh"),
      v_eps_(p.number("v_eps")) {
  u_ = declare_input("u", 2, "", false);
  b_ = declare_input("b", 2, "", true);
  y_ = declare_output("y", 2, {});
  qd_ = declare_output("qd", 2, {});
  x_ = declare_output("x", 4, {});
  Eigen::VectorXd x0(4);
  x0 << per_joint(p, "q0"), per_joint(p, "qd0");
  declare_state(x0);
}

void TwoLinkArm::calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const auto x = ctx.state();
  if (port == y_) y = x.head<2>();
  else if (port == qd_) y = x.tail<2>();
  else y = x;
}

void TwoLinkArm::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  const auto x = ctx.state();
  const auto q = x.head<2>();
  const auto qd = x.tail<2>();
  tau_ = ctx.input(u_) + ctx.input(b_);
  for (int i = 0; i < 2; ++i) {
    const double s = smooth_ ? std::tanh(qd[i] / v_eps_) : (qd[i] > 0) - (qd[i] < 0);
    tau_[i] -= fc_[i] * s + fv_[i] * qd[i];
  }
  xdot.head<2>() = qd;
  model::forward_dynamics(model_, q, qd, tau_, ws_, xdot.tail<2>());
}

BlockType TwoLinkArm::type() {
  std::vector<ParamSpec> specs = model::two_link_param_specs();
  specs.push_back(ParamSpec::vector("q0", 0.0, "initial joint angles [rad]"));
  specs.push_back(ParamSpec::vector("qd0", 0.0, "initial joint velocities [rad/s]"));
  specs.push_back(ParamSpec::vector("Fc", 0.0, "Coulomb friction per joint [N m]").nonnegative());
  specs.push_back(ParamSpec::vector("Fv", 0.0, "viscous friction per joint [N m s/rad]").nonnegative());
  specs.push_back(ParamSpec::string("friction", "sign", {"sign", "tanh"},
                                    "Coulomb law: sign(qd), or the smooth tanh(qd / v_eps)"));
  specs.push_back(ParamSpec::number("v_eps", 1e-3, "velocity scale of the tanh law [rad/s]").positive());
  return make_block_type<TwoLinkArm>("two_link_arm",
                                     "two-link rigid arm plant (paper sec. 7) with optional friction",
                                     std::move(specs));
}

}  // namespace blocksim::blocks
