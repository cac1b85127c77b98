#include "blocks/arm/two_link_arm.hpp"

#include <cmath>

namespace blocksim::blocks {

namespace {
Eigen::Vector2d per_joint(const Eigen::VectorXd& v) { return broadcast(v, 2, "one per joint"); }
}  // namespace

TwoLinkArm::TwoLinkArm(const Settings& s)
    : model_(s.arm), friction_model_(per_joint(s.Fc), per_joint(s.Fv)), v_eps_(s.v_eps) {
  work_ = declare_scratch([] { return Work(); });
  const std::string& f = s.friction;
  friction_ = f == "tanh" ? Friction::Tanh : (f == "sign" ? Friction::Sign : Friction::StickSlip);
  u_ = declare_input("u", 2, "", false);
  b_ = declare_input("b", 2, "", true);
  declare_output("y", 2, &TwoLinkArm::calc_y, Feedthrough::none(), "joint angles q");
  declare_output("qd", 2, &TwoLinkArm::calc_qd, Feedthrough::none(), "joint velocities");
  declare_output("x", 4, &TwoLinkArm::calc_x, Feedthrough::none(), "[q; qd]");
  Eigen::VectorXd x0(4);
  x0 << per_joint(s.q0), per_joint(s.qd0);
  declare_state(x0);
  declare_sparsity(JacobianPart::dy_dx(0), {{0, 0}, {1, 1}});
  declare_sparsity(JacobianPart::dy_dx(1), {{0, 2}, {1, 3}});
  declare_sparsity(JacobianPart::dy_dx(2), diagonal_pattern(4));
  if (friction_ == Friction::StickSlip && friction_model_.active()) {
    declare_modes(friction_model_.initial_modes(x0.tail(2)));
    declare_zero_crossings(friction_model_.zero_crossing_names());
  }
}

void TwoLinkArm::calc_y(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { y = ctx.state().head<2>(); }
void TwoLinkArm::calc_qd(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { y = ctx.state().tail<2>(); }
void TwoLinkArm::calc_x(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { y = ctx.state(); }

void TwoLinkArm::torque_before_friction(const Eigen::Ref<const Eigen::VectorXd>& q,
                                        const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Vector2d& tau,
                                        model::ArmWorkspace& arm, Eigen::Ref<Eigen::VectorXd> r) const {
  model::inertia_and_bias(model_, q, qd, arm);
  r = tau - arm.h;
  if (friction_ == Friction::Tanh)
    for (int i = 0; i < 2; ++i) r[i] -= friction_model_.Fc()[i] * std::tanh(qd[i] / v_eps_);
}

const int* TwoLinkArm::modes_of(const Context& ctx, int* buf) const {
  if (ctx.num_modes() == 0) return nullptr;
  buf[0] = ctx.mode(0);
  buf[1] = ctx.mode(1);
  return buf;
}

void TwoLinkArm::accelerations(const Context& ctx, const int* modes, Work& w) const {
  const auto x = ctx.state();
  const Eigen::Vector2d tau = ctx.input(u_) + ctx.input(b_);
  torque_before_friction(x.head<2>(), x.tail<2>(), tau, w.arm, w.r);
  if (friction_ == Friction::Tanh) {
    // tanh already in r; only the viscous part remains, with no Coulomb term.
    w.r -= friction_model_.Fv().cwiseProduct(x.tail<2>());
    w.qdd = w.r;
    model::solve_spd(w.arm.D, w.arm.llt, w.qdd);
  } else {
    friction_model_.accelerations(w.arm.D, w.r, x.tail<2>(), modes, w.qdd, w.f, w.friction);
  }
}

void TwoLinkArm::free_accelerations(const Context& ctx, double* qdd) const {
  const double* x = ctx.state().data();
  const double* u = ctx.input(u_).data();
  const double* b = ctx.input(b_).data();
  Eigen::Matrix2d D;
  Eigen::Vector2d h;
  model_.inertia_and_bias2(x, x + 2, D, h);
  const Eigen::VectorXd& fc = friction_model_.Fc();
  const Eigen::VectorXd& fv = friction_model_.Fv();
  for (int i = 0; i < 2; ++i) {
    const double r = (u[i] + b[i]) - h[i];  // torque_before_friction
    qdd[i] = r - fv[i] * x[2 + i];          // StickSlip::accelerations without modes
    qdd[i] -= fc[i] * model::sgn(x[2 + i]);
  }
  model::solve_spd2(D, qdd);
}

void TwoLinkArm::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  if (friction_ != Friction::Tanh && ctx.num_modes() == 0) {
    free_accelerations(ctx, xdot.data() + 2);
    xdot.head<2>() = ctx.state().tail<2>();
    return;
  }
  int buf[2];
  const int* modes = modes_of(ctx, buf);
  Work& w = ctx.scratch(work_);
  accelerations(ctx, modes, w);
  xdot.head<2>() = ctx.state().tail<2>();
  xdot.tail<2>() = w.qdd;
  if (modes)
    for (int i = 0; i < 2; ++i)
      if (modes[i] == 0) xdot[i] = 0.0;  // a stuck joint does not move
}

// x' = [qd; qdd(q, qd, u + b)]: the forward dynamics' derivatives under the frozen friction
// modes (a stuck joint's rows are zero); friction enters through its slope dFr/dqd.
void TwoLinkArm::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  int buf[2];
  const int* modes = modes_of(ctx, buf);
  Work& w = ctx.scratch(work_);
  accelerations(ctx, modes, w);
  const auto x = ctx.state();
  w.slope = friction_model_.Fv();
  if (friction_ == Friction::Tanh)
    for (int i = 0; i < 2; ++i) {
      const double th = std::tanh(x[2 + i] / v_eps_);
      w.slope[i] += friction_model_.Fc()[i] * (1 - th * th) / v_eps_;
    }
  auto A = J.dxdot_dx();
  for (int i = 0; i < 2; ++i)
    if (!modes || modes[i] != 0) A(i, 2 + i) = 1.0;
  auto Bu = J.dxdot_du(u_);
  model::forward_dynamics_derivatives(model_, x.head<2>(), x.tail<2>(), w.arm.D, w.qdd, w.slope, modes, w.d,
                                      A.bottomLeftCorner<2, 2>(), A.bottomRightCorner<2, 2>(), Bu.bottomRows<2>());
  J.dxdot_du(b_) = Bu;
  J.values(JacobianPart::dy_dx(0)).setOnes();
  J.values(JacobianPart::dy_dx(1)).setOnes();
  J.values(JacobianPart::dy_dx(2)).setOnes();
}

void TwoLinkArm::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  int buf[2];
  const int* modes = modes_of(ctx, buf);
  Work& w = ctx.scratch(work_);
  accelerations(ctx, modes, w);
  friction_model_.zero_crossings(ctx.state().tail<2>(), modes, w.f, g);
}

bool TwoLinkArm::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                              Eigen::Ref<Eigen::VectorXd> x) const {
  const Eigen::Vector2d tau = ctx.input(u_) + ctx.input(b_);
  const Eigen::Vector2d q = x.head<2>();
  model::ArmWorkspace& arm = ctx.scratch(work_).arm;
  auto eval = [&](const Eigen::VectorXd& qd, Eigen::MatrixXd& D, Eigen::VectorXd& r) {
    torque_before_friction(q, qd, tau, arm, r);
    D = arm.D;
  };
  return friction_model_.update(eval, crossed, modes, x.tail<2>());
}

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
