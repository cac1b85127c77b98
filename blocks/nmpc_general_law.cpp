#include "blocks/nmpc_general_law.hpp"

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

void NmpcGeneralLaw::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> u) const {
  const Eigen::Index k = n();
  const auto q = ctx.input(q_);
  const auto qd = ctx.input(qd_);
  model::ArmWorkspace& ws = ctx.scratch(ws_);
  Work& w = ctx.scratch(work_);
  model_->inertia(q, ws.D);
  model::bias_torques(*model_, q, qd, ws);
  ws.llt.compute(ws.D);
  w.Dinv.setIdentity();
  ws.llt.solveInPlace(w.Dinv);  // D0^-1 (symmetric)
  // Third block of M - Yr: -D0^-1 h - yrdd
  ws.tmp.noalias() = -w.Dinv * ws.h;
  ws.tmp -= ctx.input(yrdd_);
  w.err.head(k) = q - ctx.input(yr_);
  w.err.tail(k) = qd - ctx.input(yrd_);
  // rhs = D0^-T (Pi2^T [e; e'] + Pi3 (f - yrdd))
  w.rhs.noalias() = Pi2t_ * w.err;
  w.rhs.noalias() += Pi3_ * ws.tmp;
  u.noalias() = w.Dinv.transpose() * w.rhs;
  // A = D0^-T Pi3 D0^-1 + R tau_u
  w.A.noalias() = Pi3_ * w.Dinv;
  ws.C.noalias() = w.Dinv.transpose() * w.A;  // reuse C's storage
  w.A = ws.C + Rtu_;
  w.llt_a.compute(w.A);
  w.llt_a.solveInPlace(u);
  u = -u - ctx.input(eta_);
}

BlockType NmpcGeneralLaw::type() {
  ParamList<Settings> p;
  p.add(&Settings::Q, ParamSpec::matrix("Q", 1.0, "tracking weight (n x n PSD, or a number times I)"));
  p.add(&Settings::R, ParamSpec::matrix("R", 0.0, "control weight (n x n PSD, or a number times I)"));
  p.add(&Settings::tau_r, ParamSpec::number("tau_r", 1e-3, "prediction horizon tau_r [s]").positive());
  p.add(&Settings::tau_u,
        ParamSpec::number("tau_u", std::nullopt, "control horizon tau_u [s]").positive().defaults_to("tau_r"));
  p.add(&Settings::model, model::nominal_model_param());
  return make_block_type<NmpcGeneralLaw>(
      "nmpc_general_law", "NMPC law (34) for the general cost (31): weights Q, R, horizons tau_r, tau_u",
      std::move(p), BlockRole::controller);
}

}  // namespace blocksim::blocks
