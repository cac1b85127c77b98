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
int sgn(double v) { return (v > 0) - (v < 0); }
}  // namespace

TwoLinkArm::TwoLinkArm(const Params& p)
    : model_(model::two_link_params_from(p)),
      fc_(per_joint(p, "Fc")),
      fv_(per_joint(p, "Fv")),
      v_eps_(p.number("v_eps")) {
  const std::string f = p.string("friction");
  friction_ = f == "tanh" ? Friction::Tanh : (f == "sign" ? Friction::Sign : Friction::StickSlip);
  u_ = declare_input("u", 2, "", false);
  b_ = declare_input("b", 2, "", true);
  y_ = declare_output("y", 2, {});
  qd_ = declare_output("qd", 2, {});
  x_ = declare_output("x", 4, {});
  Eigen::VectorXd x0(4);
  x0 << per_joint(p, "q0"), per_joint(p, "qd0");
  declare_state(x0);
  if (friction_ == Friction::StickSlip && (fc_.array() > 0).any()) {
    declare_modes(Eigen::Vector2i(sgn(x0[2]), sgn(x0[3])));
    declare_zero_crossings({"joint0: qd=0 or f=+Fc", "joint0: f=-Fc", "joint1: qd=0 or f=+Fc", "joint1: f=-Fc"});
  }
}

void TwoLinkArm::calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const auto x = ctx.state();
  if (port == y_) y = x.head<2>();
  else if (port == qd_) y = x.tail<2>();
  else y = x;
}

void TwoLinkArm::dynamics(const Eigen::Vector2d& q, const Eigen::Vector2d& qd, const Eigen::Vector2d& tau,
                          const int* modes, Eigen::Vector2d& qdd, Eigen::Vector2d& f) const {
  model_.inertia(q, ws_.D);
  model::bias_torques(model_, q, qd, ws_);
  // r: torque on each joint before the Coulomb term.
  Eigen::Vector2d r = tau - ws_.h - fv_.cwiseProduct(qd);
  if (friction_ == Friction::Tanh) {
    for (int i = 0; i < 2; ++i) r[i] -= fc_[i] * std::tanh(qd[i] / v_eps_);
  } else if (friction_ == Friction::Sign || !modes) {
    for (int i = 0; i < 2; ++i) r[i] -= fc_[i] * sgn(qd[i]);
  }
  if (!modes) {
    llt_.compute(ws_.D);
    qdd = llt_.solve(r);
    f.setZero();
    return;
  }
  // Sliding joints carry Fc m_i; stuck joints are held at qdd_i = 0 by replacing their row
  // and column of D with the identity's (keeps the matrix symmetric positive definite).
  M_ = ws_.D;
  Eigen::Vector2d rr = r;
  for (int i = 0; i < 2; ++i) {
    if (modes[i] != 0) {
      rr[i] -= fc_[i] * modes[i];
    } else {
      M_.row(i).setZero();
      M_.col(i).setZero();
      M_(i, i) = 1.0;
      rr[i] = 0.0;
    }
  }
  // The dropped columns multiply qdd_i = 0, so the sliding rows are unchanged.
  llt_.compute(M_);
  qdd = llt_.solve(rr);
  // Holding torque of stuck joints: their row of D qdd = r - f.
  for (int i = 0; i < 2; ++i) f[i] = modes[i] == 0 ? r[i] - ws_.D.row(i).dot(qdd) : 0.0;
}

void TwoLinkArm::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  const auto x = ctx.state();
  const Eigen::Vector2d q = x.head<2>(), qd = x.tail<2>();
  const Eigen::Vector2d tau = ctx.input(u_) + ctx.input(b_);
  const int modes[2] = {ctx.num_modes() ? ctx.mode(0) : 0, ctx.num_modes() ? ctx.mode(1) : 0};
  Eigen::Vector2d qdd, f;
  dynamics(q, qd, tau, ctx.num_modes() ? modes : nullptr, qdd, f);
  xdot.head<2>() = qd;
  xdot.tail<2>() = qdd;
  for (int i = 0; i < ctx.num_modes(); ++i)
    if (modes[i] == 0) xdot[i] = 0.0;  // a stuck joint does not move
}

void TwoLinkArm::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  const auto x = ctx.state();
  const Eigen::Vector2d q = x.head<2>(), qd = x.tail<2>();
  const Eigen::Vector2d tau = ctx.input(u_) + ctx.input(b_);
  const int modes[2] = {ctx.mode(0), ctx.mode(1)};
  Eigen::Vector2d qdd, f;
  dynamics(q, qd, tau, modes, qdd, f);
  for (int i = 0; i < 2; ++i) {
    if (modes[i] != 0) {
      g[2 * i] = qd[i];
      g[2 * i + 1] = 1.0;  // unused while sliding
    } else {
      g[2 * i] = f[i] - fc_[i];
      g[2 * i + 1] = f[i] + fc_[i];
    }
  }
}

bool TwoLinkArm::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                              Eigen::Ref<Eigen::VectorXd> x) const {
  const Eigen::Vector2d tau = ctx.input(u_) + ctx.input(b_);
  bool changed = false;
  // Two joints can change each other's holding torque: settle them together.
  for (int pass = 0; pass < 3; ++pass) {
    bool any = false;
    for (int i = 0; i < 2; ++i) {
      int m[2] = {modes[0], modes[1]};
      const bool velocity_event = m[i] != 0 && (crossed[2 * i] != 0 || x[2 + i] * m[i] <= 0);
      const bool breakaway_event = m[i] == 0 && (crossed[2 * i] != 0 || crossed[2 * i + 1] != 0);
      if (m[i] != 0 && !velocity_event) continue;
      // Tentatively stuck: is the friction able to hold the joint?
      m[i] = 0;
      Eigen::Vector2d qd = x.tail<2>();
      qd[i] = 0.0;
      Eigen::Vector2d qdd, f;
      dynamics(x.head<2>(), qd, tau, m, qdd, f);
      int next = 0;
      if (std::abs(f[i]) > fc_[i] || (breakaway_event && std::abs(f[i]) >= fc_[i] * (1 - 1e-9)))
        next = f[i] > 0 ? 1 : -1;
      if (next == 0 && x[2 + i] != 0.0) {
        x[2 + i] = 0.0;  // it sticks: hold the velocity at exactly zero
        any = true;
      }
      if (next != modes[i]) {
        modes[i] = next;
        any = true;
      }
    }
    changed = changed || any;
    if (!any) break;
    static const int none[4] = {0, 0, 0, 0};
    crossed = none;  // later passes: only the values decide
  }
  return changed;
}

BlockType TwoLinkArm::type() {
  std::vector<ParamSpec> specs = model::two_link_param_specs();
  specs.push_back(ParamSpec::vector("q0", 0.0, "initial joint angles [rad]"));
  specs.push_back(ParamSpec::vector("qd0", 0.0, "initial joint velocities [rad/s]"));
  specs.push_back(ParamSpec::vector("Fc", 0.0, "Coulomb friction per joint [N m]").nonnegative());
  specs.push_back(ParamSpec::vector("Fv", 0.0, "viscous friction per joint [N m s/rad]").nonnegative());
  specs.push_back(ParamSpec::string("friction", "stick_slip", {"stick_slip", "tanh", "sign"},
                                    "Coulomb law: stick-slip with events, smooth tanh(qd / v_eps), or a blind sign(qd)"));
  specs.push_back(ParamSpec::number("v_eps", 1e-3, "velocity scale of the tanh law [rad/s]").positive());
  return make_block_type<TwoLinkArm>("two_link_arm",
                                     "two-link rigid arm plant (paper sec. 7) with optional friction",
                                     std::move(specs));
}

}  // namespace blocksim::blocks
