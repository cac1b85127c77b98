#include "blocks/arm/uncertainty_estimator_46.hpp"

#include "blocks/arm/arm_law.hpp"

namespace blocksim::blocks {

UncertaintyEstimator46::UncertaintyEstimator46(const Settings& s) : model_(model::make_arm_model(s.model)) {
  const int k = model_->dof();
  L_ = broadcast(s.L, k, "one per joint of the model");
  work_ = declare_scratch([m = model_.get()] { return Work(*m); });
  q_ = declare_input("q", k, "n: where D0, C0, G0 are evaluated (measured: (46); estimated: (61))");
  qd_ = declare_input("qd", k, "n: velocity of that point (measured or estimated)");
  yd_ = declare_input("yd", k, "n: measured velocity (C0 multiplies it)");
  ydd_ = declare_input("ydd", k, "n: measured acceleration");
  u_ = declare_input("u", k, "n: torque applied");
  declare_output("eta_hat", k, Feedthrough::none(), "n");
  declare_state(Eigen::VectorXd::Zero(k));
}

void UncertaintyEstimator46::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y = ctx.state();
}

void UncertaintyEstimator46::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  Work& w = ctx.scratch(work_);
  const auto q = ctx.input(q_), qd = ctx.input(qd_), yd = ctx.input(yd_);
  // r = C0(q, qd) yd + G0(q) - u - eta_hat
  if (yd == qd) {
    model_->bias(q, qd, w.r, w.arm.scratch.get());
  } else {
    w.v = qd + yd;
    model_->bias(q, w.v, w.h_plus, w.arm.scratch.get());
    w.v = qd - yd;
    model_->bias(q, w.v, w.h_minus, w.arm.scratch.get());
    model_->gravity(q, w.g, w.arm.scratch.get());
    w.r = 0.25 * (w.h_plus - w.h_minus) + w.g;
  }
  w.r -= ctx.input(u_) + ctx.state();
  model_->inertia(q, w.arm.D, w.arm.scratch.get());
  model::solve_spd(w.arm.D, w.arm.llt, w.r);
  xdot = L_.cwiseProduct(ctx.input(ydd_) + w.r);
}

BlockType UncertaintyEstimator46::type() {
  ParamList<Settings> p;
  p.add(&Settings::L, ParamSpec::vector("L", 100.0, "gain L = l I (number or per joint)").positive());
  p.add(&Settings::model, model::nominal_model_param());
  return make_block_type<UncertaintyEstimator46>(
      "uncertainty_estimator_46", "differential uncertainty estimator (46), or (61) fed with the observer's estimates",
      std::move(p), BlockRole::estimator);
}

}  // namespace blocksim::blocks
