#include "blocks/arm/uncertainty_estimator_45.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>

namespace blocksim::blocks {

namespace {
// Rejects `member` (the parameter m came from) unless m is symmetric positive definite.
template <class M>
void require_spd(const Eigen::MatrixXd& m, const M& member) {
  if (!m.isApprox(m.transpose(), 1e-12)) reject(member, "must be symmetric");
  Eigen::LLT<Eigen::MatrixXd> llt(m);
  if (llt.info() != Eigen::Success) reject(member, "must be positive definite");
}
}  // namespace

Eigen::MatrixXd UncertaintyEstimator45::solve_lyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q) {
  const Eigen::Index n = A.rows();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  // vec(A^T P + P A) = (I kron A^T + A^T kron I) vec(P)
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n * n, n * n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) {
      K.block(i * n, j * n, n, n) += I(i, j) * A.transpose();
      K.block(i * n, j * n, n, n) += A(j, i) * I;
    }
  const Eigen::VectorXd q = -Eigen::Map<const Eigen::VectorXd>(Q.data(), n * n);
  const Eigen::VectorXd p = K.partialPivLu().solve(q);
  Eigen::MatrixXd P = Eigen::Map<const Eigen::MatrixXd>(p.data(), n, n);
  return 0.5 * (P + P.transpose());
}

UncertaintyEstimator45::UncertaintyEstimator45(const Settings& s) : ArmLawBlock(s.model, false, false) {
  const int k = n();
  model::nmpc_gains(s.gains, k, K1_, K2_);
  from_q_ = s.Q.has_value();
  if (s.Q) {
    if (s.P.given) reject(s.Q, ": give P or Q, not both");
    const Eigen::MatrixXd Q = square(*s.Q, 2 * k);
    require_spd(Q, s.Q);
    Eigen::MatrixXd A1 = Eigen::MatrixXd::Zero(2 * k, 2 * k);
    A1.topRightCorner(k, k).setIdentity();
    A1.bottomLeftCorner(k, k) = (-K1_).asDiagonal();
    A1.bottomRightCorner(k, k) = (-K2_).asDiagonal();
    P_ = solve_lyapunov(A1, Q);
    require_spd(P_, s.Q);
  } else {
    P_ = square(s.P.value, 2 * k);
    require_spd(P_, s.P);
  }
  const Eigen::MatrixXd Gamma = square(s.Gamma, k);
  require_spd(Gamma, s.Gamma);
  Gamma_inv_ = Gamma.inverse();
  BtP_ = P_.bottomRows(k);  // B^T P with B = [0; I]
  work_ = declare_scratch([k] { return Work(k); });
  declare_output("eta_hat", k, Feedthrough::none(), "n");
  declare_state(Eigen::VectorXd::Zero(k));
  declare_sparsity(JacobianPart::dy_dx(0), diagonal_pattern(k));
}

void UncertaintyEstimator45::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y = ctx.state();
}

void UncertaintyEstimator45::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  const Eigen::Index k = n();
  Work& w = ctx.scratch(work_);
  model::ArmWorkspace& ws = ctx.scratch(ws_);
  w.ebar.head(k) = ctx.input(q_) - ctx.input(yr_);
  w.ebar.tail(k) = ctx.input(qd_) - ctx.input(yrd_);
  w.w.noalias() = BtP_ * w.ebar;
  // (D0^-1)^T w = D0^-1 w (D0 symmetric)
  model_->inertia(ctx.input(q_), ws.D, ws.scratch.get());
  model::solve_spd(ws.D, ws.llt, w.w);
  xdot.noalias() = Gamma_inv_ * w.w;
}

// eta' = Gamma^-1 D0(q)^-1 w, w = B^T P [q - yr; qd - yrd]: with v = D0^-1 w,
// d v/d q_k = D0^-1 (B^T P e_k - dD0/dq_k v).
void UncertaintyEstimator45::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  const Eigen::Index k = n();
  Work& w = ctx.scratch(work_);
  model::ArmWorkspace& ws = ctx.scratch(ws_);
  model::ArmDerivativeWorkspace& d = ctx.scratch(dws_);
  const auto q = ctx.input(q_);
  w.ebar.head(k) = q - ctx.input(yr_);
  w.ebar.tail(k) = ctx.input(qd_) - ctx.input(yrd_);
  w.w.noalias() = BtP_ * w.ebar;
  model_->inertia(q, ws.D, ws.scratch.get());
  model::invert_spd(ws.D, ws.llt, d.Minv);
  d.col.noalias() = d.Minv * w.w;       // v
  d.M.noalias() = Gamma_inv_ * d.Minv;  // Gamma^-1 D0^-1
  auto dq = J.dxdot_du(q_);
  auto dqd = J.dxdot_du(qd_);
  dq.noalias() = d.M * BtP_.leftCols(k);
  dqd.noalias() = d.M * BtP_.rightCols(k);
  J.dxdot_du(yr_) = -dq;
  J.dxdot_du(yrd_) = -dqd;
  for (Eigen::Index j = 0; j < k; ++j) {
    model_->inertia_derivative(q, static_cast<int>(j), d.dD);
    d.col2.noalias() = d.dD * d.col;
    dq.col(j).noalias() -= d.M * d.col2;
  }
  J.values(JacobianPart::dy_dx(0)).setOnes();
}

BlockType UncertaintyEstimator45::type() {
  ParamList<Settings> p;
  p.add(&Settings::P, ParamSpec::matrix("P", 1e6, "P (2n x 2n SPD, or a number times I)"));
  p.add(&Settings::Q, ParamSpec::matrix("Q", std::nullopt, "if given: solve A1^T P + P A1 = -Q for P (eq. 39)")
                          .defaults_to("none (P is used)"));
  p.add(&Settings::Gamma, ParamSpec::matrix("Gamma", 1.0, "Gamma (n x n SPD, or a number times I)"));
  p.add_group(&Settings::gains, model::nmpc_gain_params());
  p.add(&Settings::model, model::nominal_model_param());
  return make_block_type<UncertaintyEstimator45>("uncertainty_estimator_45",
                                                 "uncertainty estimator (43)/(45), guaranteed-stability form",
                                                 std::move(p), BlockRole::estimator);
}

}  // namespace blocksim::blocks
