#include "blocks/arm/nmpc_general_law.hpp"

#include <Eigen/Eigenvalues>

namespace blocksim::blocks {

Eigen::MatrixXd NmpcGeneralLaw::pi_matrix(const Eigen::MatrixXd& Q, double tau) {
  const Eigen::Index n = Q.rows();
  // int_0^tau c_i c_j for c = (1, s, s^2/2)
  const double c[3][3] = {{tau, tau * tau / 2, tau * tau * tau / 6},
                          {tau * tau / 2, tau * tau * tau / 3, tau * tau * tau * tau / 8},
                          {tau * tau * tau / 6, tau * tau * tau * tau / 8, tau * tau * tau * tau * tau / 20}};
  Eigen::MatrixXd Pi(3 * n, 3 * n);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) Pi.block(i * n, j * n, n, n) = c[i][j] * Q;
  return Pi;
}

NmpcGeneralLaw::NmpcGeneralLaw(const Settings& s) : ArmLawBlock(s.model, true, true) {
  const int k = n();
  const Eigen::MatrixXd Q = square(s.Q, k);
  const Eigen::MatrixXd R = square(s.R, k);
  if (!Q.isApprox(Q.transpose(), 1e-12)) reject(s.Q, "must be symmetric");
  if (!R.isApprox(R.transpose(), 1e-12)) reject(s.R, "must be symmetric");
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> qe(Q), re(R);
  if (qe.eigenvalues().minCoeff() < 0) reject(s.Q, "must be positive semi-definite");
  if (re.eigenvalues().minCoeff() < 0) reject(s.R, "must be positive semi-definite");
  const double tau_r = s.tau_r;
  const double tau_u = s.tau_u.value_or(tau_r);
  const Eigen::MatrixXd Pi = pi_matrix(Q, tau_r);
  Pi2t_ = Pi.block(2 * k, 0, k, 2 * k);  // [Pi2^T] = third block row, first two columns
  Pi3_ = Pi.block(2 * k, 2 * k, k, k);
  Rtu_ = R * tau_u;
  // The Hessian D0^-T Pi3 D0^-1 + R tau_u must be positive definite for a unique minimum.
  if (qe.eigenvalues().minCoeff() <= 0 && re.eigenvalues().minCoeff() <= 0)
    reject(s.Q, "or R must be positive definite for the cost (31) to have a unique minimum");
  work_ = declare_scratch([k] { return Work(k); });
  declare_output("u", k, "n");
}

void NmpcGeneralLaw::solve(const Context& ctx, model::ArmWorkspace& ws, Work& w) const {
  const Eigen::Index k = n();
  const auto q = ctx.input(q_);
  const auto qd = ctx.input(qd_);
  model::inertia_and_bias(*model_, q, qd, ws);
  ws.llt.compute(ws.D);
  w.Dinv.setIdentity();
  ws.llt.solveInPlace(w.Dinv);  // D0^-1 (symmetric)
  // Third block of M - Yr: -D0^-1 h - yrdd
  ws.tmp.noalias() = -w.Dinv * ws.h;
  ws.tmp -= ctx.input(yrdd_);
  w.err.head(k) = q - ctx.input(yr_);
  w.err.tail(k) = qd - ctx.input(yrd_);
  // rhs = Pi2^T [e; e'] + Pi3 (f - yrdd);  s = D0^-T rhs
  w.rhs.noalias() = Pi2t_ * w.err;
  w.rhs.noalias() += Pi3_ * ws.tmp;
  w.up.noalias() = w.Dinv.transpose() * w.rhs;
  // A = D0^-T Pi3 D0^-1 + R tau_u
  w.Pi3M.noalias() = Pi3_ * w.Dinv;
  w.A.noalias() = w.Dinv.transpose() * w.Pi3M;
  w.A += Rtu_;
  w.llt_a.compute(w.A);
  w.llt_a.solveInPlace(w.up);  // u + eta = -A^-1 s
}

void NmpcGeneralLaw::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> u) const {
  Work& w = ctx.scratch(work_);
  solve(ctx, workspace(ctx), w);
  u = -w.up - ctx.input(eta_);
}

// u = -A^-1 s - eta with M = D0^-1, s = M rhs, A = M Pi3 M + R tau_u. For a parameter z:
//   dM = -M dD M,  d rhs = Pi2^T d[e; e'] - Pi3 (dM h + M dh + d yrdd),
//   du = -A^-1 (dM rhs + M d rhs - (dM Pi3 M + M Pi3 dM) A^-1 s).
void NmpcGeneralLaw::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  const Eigen::Index k = n();
  model::ArmWorkspace& ws = workspace(ctx);
  model::ArmDerivativeWorkspace& d = ctx.scratch(dws_);
  Work& w = ctx.scratch(work_);
  solve(ctx, ws, w);
  const auto q = ctx.input(q_);
  model_->bias_derivatives(q, ctx.input(qd_), d.dh_dq, d.dh_dqd);
  auto dq = J.dy_du(0, q_), dqd = J.dy_du(0, qd_), dyr = J.dy_du(0, yr_), dyrd = J.dy_du(0, yrd_),
       dyrdd = J.dy_du(0, yrdd_);
  // du = -A^-1 M d rhs for the parameters that leave M alone; d rhs into v1.
  auto through_rhs = [&](Eigen::Ref<Eigen::MatrixXd> out, Eigen::Index j) {
    w.v2.noalias() = w.Dinv * w.v1;
    w.llt_a.solveInPlace(w.v2);
    out.col(j) = -w.v2;
  };
  for (Eigen::Index j = 0; j < k; ++j) {
    // qd_j: d rhs = Pi2^T e_(k+j) - Pi3 M dh/dqd_j
    w.v3.noalias() = w.Dinv * d.dh_dqd.col(j);
    w.v1 = Pi2t_.col(k + j);
    w.v1.noalias() -= Pi3_ * w.v3;
    through_rhs(dqd, j);
    w.v1 = -Pi2t_.col(j);
    through_rhs(dyr, j);
    w.v1 = -Pi2t_.col(k + j);
    through_rhs(dyrd, j);
    w.v1 = -Pi3_.col(j);
    through_rhs(dyrdd, j);
    // q_j: M changes too.
    model_->inertia_derivative(q, static_cast<int>(j), d.dD);
    d.M.noalias() = d.dD * w.Dinv;
    w.dM.noalias() = -w.Dinv * d.M;
    w.v3.noalias() = w.dM * ws.h;
    w.v3.noalias() += w.Dinv * d.dh_dq.col(j);
    w.v1 = Pi2t_.col(j);
    w.v1.noalias() -= Pi3_ * w.v3;   // d rhs
    w.v2.noalias() = w.Dinv * w.v1;  // M d rhs
    w.v2.noalias() += w.dM * w.rhs;  // + dM rhs
    w.v3.noalias() = w.Pi3M * w.up;  // Pi3 M u'
    w.v2.noalias() -= w.dM * w.v3;   // - dM Pi3 M u'
    w.v3.noalias() = w.dM * w.up;
    w.v4.noalias() = Pi3_ * w.v3;
    w.v2.noalias() -= w.Dinv * w.v4;  // - M Pi3 dM u'
    w.llt_a.solveInPlace(w.v2);
    dq.col(j) = -w.v2;
  }
  J.dy_du(0, eta_) = -Eigen::MatrixXd::Identity(k, k);
}

BlockType NmpcGeneralLaw::type() {
  ParamList<Settings> p;
  p.add(&Settings::Q, ParamSpec::matrix("Q", 1.0, "tracking weight (n x n PSD, or a number times I)"));
  p.add(&Settings::R, ParamSpec::matrix("R", 0.0, "control weight (n x n PSD, or a number times I)"));
  p.add(&Settings::tau_r, ParamSpec::number("tau_r", 1e-3, "prediction horizon tau_r [s]").positive());
  p.add(&Settings::tau_u,
        ParamSpec::number("tau_u", std::nullopt, "control horizon tau_u [s]").positive().defaults_to("tau_r"));
  p.add(&Settings::model, model::nominal_model_param());
  return make_block_type<NmpcGeneralLaw>("nmpc_general_law",
                                         "NMPC law (34) for the general cost (31): weights Q, R, horizons tau_r, tau_u",
                                         std::move(p), BlockRole::controller);
}

}  // namespace blocksim::blocks
