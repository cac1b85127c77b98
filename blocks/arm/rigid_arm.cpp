#include "blocks/arm/rigid_arm.hpp"

#include <cmath>

#include "framework/core/diagnostics.hpp"

namespace blocksim::blocks {

RigidArm::RigidArm(const Settings& s) : RigidArm(s, model::make_arm_model(s.model)) {}

RigidArm::RigidArm(const Settings& s, std::unique_ptr<model::RigidArmModel> model)
    : model_(std::move(model)),
      friction_model_(broadcast(s.Fc, model_->dof(), "one per joint of the model"),
                      broadcast(s.Fv, model_->dof(), "one per joint of the model")),
      v_eps_(s.v_eps) {
  const int k = n();
  work_ = declare_scratch([m = model_.get()] { return Work(*m); });
  const std::string& f = s.friction;
  friction_ = f == "tanh" ? Friction::Tanh : (f == "sign" ? Friction::Sign : Friction::StickSlip);
  u_ = declare_input("u", k, "n", false);
  b_ = declare_input("b", k, "n", true);
  declare_output("y", k, &RigidArm::calc_y, Feedthrough::none(), "n: joint positions q");
  declare_output("qd", k, &RigidArm::calc_qd, Feedthrough::none(), "n: joint velocities");
  declare_output("x", 2 * k, &RigidArm::calc_x, Feedthrough::none(), "2n: [q; qd]");
  // The acceleration reads the torques directly: an ideal accelerometer, for the
  // estimators that need y'' ((46), (61)).
  declare_output("qdd", k, &RigidArm::calc_qdd, Feedthrough::of({u_, b_}), "n: joint accelerations");
  Eigen::VectorXd x0(2 * k);
  x0 << broadcast(s.q0, k, "one per joint of the model"), broadcast(s.qd0, k, "one per joint of the model");
  declare_state(x0);
  SparsityPattern py, pqd;
  for (int i = 0; i < k; ++i) {
    py.push_back({i, i});
    pqd.push_back({i, k + i});
  }
  declare_sparsity(JacobianPart::dy_dx(0), py);
  declare_sparsity(JacobianPart::dy_dx(1), pqd);
  declare_sparsity(JacobianPart::dy_dx(2), diagonal_pattern(2 * k));
  std::vector<std::string> zc;
  Eigen::VectorXi modes;
  if (friction_ == Friction::StickSlip && friction_model_.active()) {
    modes = friction_model_.initial_modes(x0.tail(k));
    zc = friction_model_.zero_crossing_names();
    n_friction_zc_ = static_cast<int>(zc.size());
  }
  if (s.position_limits == "stop") {
    const model::JointLimits* lim = model_->joint_limits();
    if (!lim) reject(s.position_limits, ": the model (" + model_->describe() + ") has no joint limits");
    for (int i = 0; i < k; ++i)
      for (int side : {-1, 1}) {
        const double bound = side < 0 ? lim->lower[i] : lim->upper[i];
        if (!std::isfinite(bound)) continue;
        if ((side < 0 && x0[i] < bound) || (side > 0 && x0[i] > bound))
          reject(s.q0, ": joint " + std::to_string(i + 1) + " starts outside its position limits [" +
                           std::to_string(lim->lower[i]) + ", " + std::to_string(lim->upper[i]) + "]");
        limit_joint_.push_back(i);
        limit_side_.push_back(side);
        zc.push_back("joint" + std::to_string(i + 1) + (side < 0 ? ".lower_limit" : ".upper_limit"));
      }
  }
  // The engine hands crossings to blocks with modes: a watched limit has one (always 0).
  if (!limit_joint_.empty()) {
    const auto m = modes.size();
    modes.conservativeResize(m + static_cast<Eigen::Index>(limit_joint_.size()));
    modes.tail(static_cast<Eigen::Index>(limit_joint_.size())).setZero();
  }
  if (modes.size() > 0) declare_modes(modes);
  if (!zc.empty()) declare_zero_crossings(zc);
  if (friction_ != Friction::Tanh && modes.size() == 0)
    two_link_ = dynamic_cast<const model::TwoLinkModel*>(model_.get());
}

void RigidArm::calc_y(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { y = ctx.state().head(n()); }
void RigidArm::calc_qd(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { y = ctx.state().tail(n()); }
void RigidArm::calc_x(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { y = ctx.state(); }

void RigidArm::torque_before_friction(const Eigen::Ref<const Eigen::VectorXd>& q,
                                      const Eigen::Ref<const Eigen::VectorXd>& qd,
                                      const Eigen::Ref<const Eigen::VectorXd>& tau, model::ArmWorkspace& arm,
                                      Eigen::Ref<Eigen::VectorXd> r) const {
  model::inertia_and_bias(*model_, q, qd, arm);
  r = tau - arm.h;
  if (friction_ == Friction::Tanh)
    for (int i = 0; i < n(); ++i) r[i] -= friction_model_.Fc()[i] * std::tanh(qd[i] / v_eps_);
}

const int* RigidArm::modes_of(const Context& ctx, Work& w) const {
  if (n_friction_zc_ == 0) return nullptr;
  for (int i = 0; i < n(); ++i) w.modes[i] = ctx.mode(i);
  return w.modes.data();
}

void RigidArm::accelerations(const Context& ctx, const int* modes, Work& w) const {
  const auto x = ctx.state();
  const int k = n();
  w.qdd = ctx.input(u_) + ctx.input(b_);  // tau, for the moment
  torque_before_friction(x.head(k), x.tail(k), w.qdd, w.arm, w.r);
  if (friction_ == Friction::Tanh) {
    w.r -= friction_model_.Fv().cwiseProduct(x.tail(k));
    w.qdd = w.r;
    model::solve_spd(w.arm.D, w.arm.llt, w.qdd);
  } else {
    friction_model_.accelerations(w.arm.D, w.r, x.tail(k), modes, w.qdd, w.f, w.friction);
  }
}

void RigidArm::free_accelerations2(const Context& ctx, double* qdd) const {
  const double* x = ctx.state().data();
  const double* u = ctx.input(u_).data();
  const double* b = ctx.input(b_).data();
  Eigen::Matrix2d D;
  Eigen::Vector2d h;
  two_link_->inertia_and_bias2(x, x + 2, D, h);
  const Eigen::VectorXd& fc = friction_model_.Fc();
  const Eigen::VectorXd& fv = friction_model_.Fv();
  for (int i = 0; i < 2; ++i) {
    const double r = (u[i] + b[i]) - h[i];  // torque_before_friction
    qdd[i] = r - fv[i] * x[2 + i];          // StickSlip::accelerations without modes
    qdd[i] -= fc[i] * model::sgn(x[2 + i]);
  }
  model::solve_spd2(D, qdd);
}

void RigidArm::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  if (two_link_) {
    free_accelerations2(ctx, xdot.data() + 2);
    xdot.head<2>() = ctx.state().tail<2>();
    return;
  }
  Work& w = ctx.scratch(work_);
  const int* modes = modes_of(ctx, w);
  accelerations(ctx, modes, w);
  const int k = n();
  xdot.head(k) = ctx.state().tail(k);
  xdot.tail(k) = w.qdd;
  if (modes)
    for (int i = 0; i < k; ++i)
      if (modes[i] == 0) xdot[i] = 0.0;  // a stuck joint does not move
}

void RigidArm::calc_qdd(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  if (two_link_) {
    free_accelerations2(ctx, y.data());
    return;
  }
  Work& w = ctx.scratch(work_);
  accelerations(ctx, modes_of(ctx, w), w);
  y = w.qdd;
}

void RigidArm::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  Work& w = ctx.scratch(work_);
  const int* modes = modes_of(ctx, w);
  accelerations(ctx, modes, w);
  const auto x = ctx.state();
  const int k = n();
  w.slope = friction_model_.Fv();
  if (friction_ == Friction::Tanh)
    for (int i = 0; i < k; ++i) {
      const double th = std::tanh(x[k + i] / v_eps_);
      w.slope[i] += friction_model_.Fc()[i] * (1 - th * th) / v_eps_;
    }
  auto A = J.dxdot_dx();
  for (int i = 0; i < k; ++i)
    if (!modes || modes[i] != 0) A(i, k + i) = 1.0;
  auto Bu = J.dxdot_du(u_);
  model::forward_dynamics_derivatives(*model_, x.head(k), x.tail(k), w.arm.D, w.qdd, w.slope, modes, w.d,
                                      A.bottomLeftCorner(k, k), A.bottomRightCorner(k, k), Bu.bottomRows(k));
  J.dxdot_du(b_) = Bu;
  J.dy_dx(3) = A.bottomRows(k);  // qdd is xdot's lower half
  J.dy_du(3, u_) = Bu.bottomRows(k);
  J.dy_du(3, b_) = Bu.bottomRows(k);
  J.values(JacobianPart::dy_dx(0)).setOnes();
  J.values(JacobianPart::dy_dx(1)).setOnes();
  J.values(JacobianPart::dy_dx(2)).setOnes();
}

void RigidArm::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  const int k = n();
  if (n_friction_zc_ > 0) {
    Work& w = ctx.scratch(work_);
    const int* modes = modes_of(ctx, w);
    accelerations(ctx, modes, w);
    friction_model_.zero_crossings(ctx.state().tail(k), modes, w.f, g.head(n_friction_zc_));
  }
  const model::JointLimits* lim = model_->joint_limits();
  for (std::size_t c = 0; c < limit_joint_.size(); ++c) {
    const int i = limit_joint_[c];
    const double q = ctx.state()[i];
    g[n_friction_zc_ + static_cast<Eigen::Index>(c)] = limit_side_[c] < 0 ? q - lim->lower[i] : lim->upper[i] - q;
  }
}

bool RigidArm::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                            Eigen::Ref<Eigen::VectorXd> x) const {
  const int k = n();
  if (crossed)
    for (std::size_t c = 0; c < limit_joint_.size(); ++c)
      if (crossed[n_friction_zc_ + c] != 0) {
        const int i = limit_joint_[c];
        const model::JointLimits* lim = model_->joint_limits();
        throw SimulationError("joint " + std::to_string(i + 1) + " of the arm reached its " +
                              (limit_side_[c] < 0 ? "lower" : "upper") + " position limit " +
                              fmt_number(limit_side_[c] < 0 ? lim->lower[i] : lim->upper[i]) +
                              " at t = " + fmt_number(ctx.time()) + " (\"position_limits\": \"stop\")");
      }
  if (n_friction_zc_ == 0) return false;
  Work& w = ctx.scratch(work_);
  w.qdd = ctx.input(u_) + ctx.input(b_);  // the applied torque (no copies: this runs at every event)
  const auto q = x.head(k);
  auto eval = [&](const Eigen::VectorXd& qd, Eigen::MatrixXd& D, Eigen::VectorXd& r) {
    torque_before_friction(q, qd, w.qdd, w.arm, r);
    D = w.arm.D;
  };
  return friction_model_.update(eval, crossed, modes.head(k), x.tail(k));
}

BlockType RigidArm::type() {
  ParamList<Settings> p;
  p.add(&Settings::model,
        ParamSpec::object("model", {{"type", "two_link"}},
                          "the arm: {\"type\": \"urdf\", \"file\", \"base\", \"tip\", \"gravity\", \"payload\"} or "
                          "{\"type\": \"two_link\", m1 ... g}"));
  p.add(&Settings::q0, ParamSpec::vector("q0", 0.0, "initial joint positions (a number: every joint)"));
  p.add(&Settings::qd0, ParamSpec::vector("qd0", 0.0, "initial joint velocities"));
  p.add(&Settings::Fc, ParamSpec::vector("Fc", 0.0, "Coulomb friction per joint").nonnegative());
  p.add(&Settings::Fv, ParamSpec::vector("Fv", 0.0, "viscous friction per joint").nonnegative());
  p.add(&Settings::friction,
        ParamSpec::string("friction", "stick_slip", {"stick_slip", "tanh", "sign"},
                          "Coulomb law: stick-slip with events, smooth tanh(qd / v_eps), or a blind sign(qd)"));
  p.add(&Settings::v_eps, ParamSpec::number("v_eps", 1e-3, "velocity scale of the tanh law").positive());
  p.add(&Settings::position_limits,
        ParamSpec::string("position_limits", "ignore", {"ignore", "stop"},
                          "the model's joint position limits: not watched, or a state event that ends the run"));
  return make_block_type<RigidArm>("rigid_arm", "serial rigid arm plant of any size (URDF or two-link model)",
                                   std::move(p), BlockRole::plant);
}

}  // namespace blocksim::blocks
