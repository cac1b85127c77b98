#include "blocks/arm/high_gain_observer.hpp"

#include "blocks/arm/arm_law.hpp"

namespace blocksim::blocks {

HighGainObserver::HighGainObserver(const Settings& s) : model_(model::make_arm_model(s.model)), h1_(s.h1), h2_(s.h2) {
  ws_ = declare_scratch([m = model_.get()] { return model::ArmWorkspace(*m); });
  dws_ = declare_scratch([n = model_->dof()] { return Work(n); });
  memo_ = declare_shared_scratch(model::arm_memo_key(s.model), [n = model_->dof()] { return model::ArmEvalMemo(n); });
  if (s.eps > 0) {
    if (s.h1.given || s.h2.given) reject(s.eps, ": give either h1, h2 or gamma1, gamma2, eps, not both");
    if (!(s.gamma1 > 0) || !(s.gamma2 > 0)) reject(s.gamma1, "and gamma2 must be > 0 with eps");
    h1_ = s.gamma1 / s.eps;
    h2_ = s.gamma2 / (s.eps * s.eps);
  }
  const int n = model_->dof();
  y_ = declare_input("y", n, "n: measured position");
  u_ = declare_input("u", n, "n: applied torque");
  eta_ = declare_input("eta", n, "n: uncertainty estimate", true);
  declare_output("xh1", n, &HighGainObserver::calc_xh1, Feedthrough::none(), "n");
  declare_output("xh2", n, &HighGainObserver::calc_xh2, Feedthrough::none(), "n");
  declare_output("xh", 2 * n, &HighGainObserver::calc_xh, Feedthrough::none(), "2n");
  Eigen::VectorXd x0 = s.x_hat0;
  if (x0.size() == 1) x0 = Eigen::VectorXd::Constant(2 * n, x0[0]);
  if (x0.size() != 2 * n)
    reject(s.x_hat0, "must have " + std::to_string(2 * n) + " elements [q; qd], got " + std::to_string(x0.size()));
  declare_state(x0);
  SparsityPattern head, tail;
  for (int i = 0; i < n; ++i) {
    head.emplace_back(i, i);
    tail.emplace_back(i, n + i);
  }
  declare_sparsity(JacobianPart::dy_dx(0), head);
  declare_sparsity(JacobianPart::dy_dx(1), tail);
  declare_sparsity(JacobianPart::dy_dx(2), diagonal_pattern(2 * n));
}

void HighGainObserver::calc_xh1(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y = ctx.state().head(y.size());
}
void HighGainObserver::calc_xh2(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y = ctx.state().tail(y.size());
}
void HighGainObserver::calc_xh(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { y = ctx.state(); }

namespace {

// The observer's derivatives in storage of N elements per half (Eigen::Dynamic: any n):
//   xh1' = xh2 + h1 (y - xh1),  xh2' = D0^-1 (u + eta - C0 xh2 - G0) + h2 (y - xh1).
// The two-link arm's case is N = 2: the same code, the same operations in the same order
// (solve_spd takes the 2 x 2 closed form for either), so the same bits.
template <int N>
void observer_derivatives(const model::RigidArmModel& m, double h1, double h2,
                          const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& y,
                          const Eigen::Ref<const Eigen::VectorXd>& u, const Eigen::Ref<const Eigen::VectorXd>& eta,
                          model::ArmWorkspace& ws, Eigen::Ref<Eigen::VectorXd> xdot) {
  using V = Eigen::Matrix<double, N, 1>;
  const Eigen::Index n = x.size() / 2;
  const Eigen::Map<const V> xh1(x.data(), n), xh2(x.data() + n, n), ym(y.data(), n);
  Eigen::Map<V> d1(xdot.data(), n), d2(xdot.data() + n, n);
  model::inertia_and_bias(m, x.head(n), x.tail(n), ws);
  d2 = (Eigen::Map<const V>(u.data(), n) + Eigen::Map<const V>(eta.data(), n)) - Eigen::Map<const V>(ws.h.data(), n);
  model::solve_spd(ws.D, ws.llt, xdot.tail(n));
  d2 += h2 * (ym - xh1);
  d1 = xh2 + h1 * (ym - xh1);
}

}  // namespace

void HighGainObserver::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  const auto x = ctx.state();
  model::ArmWorkspace& ws = model::with_memo(ctx.scratch(ws_), ctx.scratch(memo_));
  if (x.size() == 4)
    observer_derivatives<2>(*model_, h1_, h2_, x, ctx.input(y_), ctx.input(u_), ctx.input(eta_), ws, xdot);
  else
    observer_derivatives<Eigen::Dynamic>(*model_, h1_, h2_, x, ctx.input(y_), ctx.input(u_), ctx.input(eta_), ws, xdot);
}

// xh1' = xh2 + h1 (y - xh1), xh2' = qdd0(xh1, xh2, u + eta) + h2 (y - xh1): the nominal
// model's forward-dynamics derivatives plus the gains.
void HighGainObserver::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  const auto x = ctx.state();
  const Eigen::Index n = x.size() / 2;
  model::ArmWorkspace& ws = model::with_memo(ctx.scratch(ws_), ctx.scratch(memo_));
  Work& w = ctx.scratch(dws_);
  ws.tmp = ctx.input(u_) + ctx.input(eta_);
  model::forward_dynamics(*model_, x.head(n), x.tail(n), ws.tmp, ws, w.qdd);
  auto A = J.dxdot_dx();
  auto Bu = J.dxdot_du(u_);
  model::forward_dynamics_derivatives(*model_, x.head(n), x.tail(n), ws.D, w.qdd, w.no_friction, nullptr, w.d,
                                      A.bottomLeftCorner(n, n), A.bottomRightCorner(n, n), Bu.bottomRows(n));
  J.dxdot_du(eta_) = Bu;
  auto By = J.dxdot_du(y_);
  for (Eigen::Index i = 0; i < n; ++i) {
    A(i, i) = -h1_;
    A(i, n + i) = 1.0;
    A(n + i, i) -= h2_;
    By(i, i) = h1_;
    By(n + i, i) = h2_;
  }
  J.values(JacobianPart::dy_dx(0)).setOnes();
  J.values(JacobianPart::dy_dx(1)).setOnes();
  J.values(JacobianPart::dy_dx(2)).setOnes();
}

BlockType HighGainObserver::type() {
  ParamList<Settings> p;
  p.add(&Settings::h1, ParamSpec::number("h1", 1e4, "gain H1 = h1 I [1/s]").positive());
  p.add(&Settings::h2, ParamSpec::number("h2", 1e8, "gain H2 = h2 I [1/s^2]").positive());
  p.add(&Settings::gamma1,
        ParamSpec::number("gamma1", 0.0, "eq. 56: h1 = gamma1 / eps (used when eps > 0)").nonnegative());
  p.add(&Settings::gamma2,
        ParamSpec::number("gamma2", 0.0, "eq. 56: h2 = gamma2 / eps^2 (used when eps > 0)").nonnegative());
  p.add(&Settings::eps,
        ParamSpec::number("eps", 0.0, "eq. 56: 0 < eps <= 1; 0 means use h1, h2").nonnegative().at_most(1.0));
  p.add(&Settings::x_hat0, ParamSpec::vector("x_hat0", 0.0, "initial estimate [q; qd] (2n, or a number)"));
  p.add(&Settings::model, model::nominal_model_param());
  return make_block_type<HighGainObserver>(
      "high_gain_observer", "high-gain state observer (52)-(53), gains h1, h2 or gamma1, gamma2, eps (56)",
      std::move(p), BlockRole::estimator);
}

}  // namespace blocksim::blocks
