#include "blocks/arm/arm_law.hpp"

namespace blocksim::model {

ParamSpec nominal_model_param() {
  return ParamSpec::object("model", {{"type", "two_link"}},
                           "nominal arm model {\"type\": \"two_link\", m1, l1, lc1, I1, m2, l2, lc2, I2, g} (missing "
                           "values are the paper's nominal ones) or {\"type\": \"urdf\", \"file\", \"base\", \"tip\", "
                           "\"gravity\", \"payload\"}");
}

ParamList<NmpcGains> nmpc_gain_params() {
  ParamList<NmpcGains> p;
  p.add(&NmpcGains::tau_r, ParamSpec::number("tau_r", NmpcGains{}.tau_r, "prediction time tau_r [s]").positive());
  p.add(&NmpcGains::K1, ParamSpec::vector("K1", std::nullopt, "position gain (an element 0 also means the rule)")
                            .nonnegative()
                            .defaults_to("10 / (3 tau_r^2)"));
  p.add(&NmpcGains::K2, ParamSpec::vector("K2", std::nullopt, "velocity gain (an element 0 also means the rule)")
                            .nonnegative()
                            .defaults_to("5 / (2 tau_r)"));
  return p;
}

void nmpc_gains(const NmpcGains& g, int n, Eigen::VectorXd& K1, Eigen::VectorXd& K2) {
  const double tau = g.tau_r;
  const std::string why = "one per joint of the model";
  K1 = g.K1 ? broadcast(*g.K1, n, why) : Eigen::VectorXd::Zero(n);
  K2 = g.K2 ? broadcast(*g.K2, n, why) : Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    if (K1[i] == 0.0) K1[i] = 10.0 / (3.0 * tau * tau);
    if (K2[i] == 0.0) K2[i] = 5.0 / (2.0 * tau);
  }
}

namespace {

// computed_torque's arithmetic in storage of N elements (Eigen::Dynamic: any n). The
// two-link arm's case, every evaluation of figure 5's law, is N = 2, where Eigen's
// dynamic-size expressions cost more than the arithmetic; it is the same code, the same
// operations in the same order, so the same bits.
template <int N>
void computed_torque_n(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                       const Eigen::Ref<const Eigen::VectorXd>& yr, const Eigen::Ref<const Eigen::VectorXd>& yrd,
                       const Eigen::Ref<const Eigen::VectorXd>& yrdd, const Eigen::Ref<const Eigen::VectorXd>& eta,
                       const Eigen::VectorXd& K1, const Eigen::VectorXd& K2, ArmWorkspace& ws,
                       Eigen::Ref<Eigen::VectorXd> u) {
  using V = Eigen::Matrix<double, N, 1>;
  using M = Eigen::Matrix<double, N, N>;
  const Eigen::Index n = q.size();
  auto in = [n](const auto& v) { return Eigen::Map<const V>(v.data(), n); };
  // v = yr'' - K2 (qd - yr') - K1 (q - yr)                                  (eq. 16)
  Eigen::Map<V> v(ws.tmp.data(), n);
  v = in(yrdd)-in(K2).cwiseProduct(in(qd)-in(yrd)) - in(K1).cwiseProduct(in(q)-in(yr));
  // u = D0 (v + D0^-1 (C0 qd + G0)) - eta = D0 v + h - eta                   (eq. 15, 36)
  Eigen::Map<V> out(u.data(), n);
  out = Eigen::Map<const M>(ws.D.data(), n, n).lazyProduct(v);
  out += in(ws.h) - in(eta);
}

}  // namespace

void computed_torque(const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q,
                     const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& yr,
                     const Eigen::Ref<const Eigen::VectorXd>& yrd, const Eigen::Ref<const Eigen::VectorXd>& yrdd,
                     const Eigen::Ref<const Eigen::VectorXd>& eta, const Eigen::VectorXd& K1, const Eigen::VectorXd& K2,
                     ArmWorkspace& ws, Eigen::Ref<Eigen::VectorXd> u) {
  inertia_and_bias(m, q, qd, ws);
  if (q.size() == 2)
    computed_torque_n<2>(q, qd, yr, yrd, yrdd, eta, K1, K2, ws, u);
  else
    computed_torque_n<Eigen::Dynamic>(q, qd, yr, yrd, yrdd, eta, K1, K2, ws, u);
}

void computed_torque_derivatives(
    const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
    const Eigen::Ref<const Eigen::VectorXd>& yr, const Eigen::Ref<const Eigen::VectorXd>& yrd,
    const Eigen::Ref<const Eigen::VectorXd>& yrdd, const Eigen::VectorXd& K1, const Eigen::VectorXd& K2,
    ArmWorkspace& ws, ArmDerivativeWorkspace& w, Eigen::Ref<Eigen::MatrixXd> du_dq, Eigen::Ref<Eigen::MatrixXd> du_dqd,
    Eigen::Ref<Eigen::MatrixXd> du_dyr, Eigen::Ref<Eigen::MatrixXd> du_dyrd, Eigen::Ref<Eigen::MatrixXd> du_dyrdd) {
  const Eigen::Index n = q.size();
  m.inertia(q, ws.D, ws.scratch.get());
  m.bias_derivatives(q, qd, w.dh_dq, w.dh_dqd);
  ws.tmp = yrdd - K2.cwiseProduct(qd - yrd) - K1.cwiseProduct(q - yr);  // v of (16)
  // u = D(q) v + h(q, qd) - eta:  du/dq_k = dD/dq_k v - D_k K1_k + dh/dq_k, ...
  for (Eigen::Index k = 0; k < n; ++k) {
    m.inertia_derivative(q, static_cast<int>(k), w.dD);
    du_dq.col(k).noalias() = w.dD.lazyProduct(ws.tmp);
    du_dq.col(k) += w.dh_dq.col(k) - K1[k] * ws.D.col(k);
    du_dqd.col(k) = w.dh_dqd.col(k) - K2[k] * ws.D.col(k);
    du_dyr.col(k) = K1[k] * ws.D.col(k);
    du_dyrd.col(k) = K2[k] * ws.D.col(k);
  }
  du_dyrdd = ws.D;
}

void ArmLawBlock::calc_computed_torque(const Context& ctx, const Eigen::VectorXd& K1, const Eigen::VectorXd& K2,
                                       Eigen::Ref<Eigen::VectorXd> u) const {
  computed_torque(*model_, ctx.input(q_), ctx.input(qd_), ctx.input(yr_), ctx.input(yrd_), ctx.input(yrdd_),
                  ctx.input(eta_), K1, K2, workspace(ctx), u);
}

void ArmLawBlock::calc_computed_torque_jacobian(const Context& ctx, const Eigen::VectorXd& K1,
                                                const Eigen::VectorXd& K2, const BlockJacobian& J) const {
  computed_torque_derivatives(*model_, ctx.input(q_), ctx.input(qd_), ctx.input(yr_), ctx.input(yrd_), ctx.input(yrdd_),
                              K1, K2, workspace(ctx), ctx.scratch(dws_), J.dy_du(0, q_), J.dy_du(0, qd_),
                              J.dy_du(0, yr_), J.dy_du(0, yrd_), J.dy_du(0, yrdd_));
  J.dy_du(0, eta_) = -Eigen::MatrixXd::Identity(n(), n());
}

ArmLawBlock::ArmLawBlock(const nlohmann::json& model, bool with_yrdd, bool with_eta) : model_(make_arm_model(model)) {
  ws_ = declare_scratch([m = model_.get()] { return ArmWorkspace(*m); });
  dws_ = declare_scratch([n = model_->dof()] { return ArmDerivativeWorkspace(n); });
  memo_ = declare_shared_scratch(arm_memo_key(model), [n = model_->dof()] { return ArmEvalMemo(n); });
  const int k = model_->dof();
  q_ = declare_input("q", k, "n: position (measured or estimated)");
  qd_ = declare_input("qd", k, "n: velocity (measured or estimated)");
  yr_ = declare_input("yr", k, "n");
  yrd_ = declare_input("yrd", k, "n");
  if (with_yrdd) yrdd_ = declare_input("yrdd", k, "n");
  if (with_eta) eta_ = declare_input("eta", k, "n: uncertainty estimate", true);
}

}  // namespace blocksim::model
