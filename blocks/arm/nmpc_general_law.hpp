// nmpc_general_law: the NMPC law for the general cost (31) with tracking and control
// weights.
//   inputs:  q, qd, yr, yrd, yrdd (n); eta (n, optional, subtracted from u like in (36))
//   outputs: u (n), direct feedthrough from every input. No states.
//
//   J = 1/2 int_0^tau_r e(t+tau)^T Q e(t+tau) dtau + 1/2 int_0^tau_u u^T R u dtau    (eq. 31)
//   u = -(D0^-T Pi3 D0^-1 + R tau_u)^-1 D0^-T [Pi2^T Pi3] (M - Yr) - eta             (eq. 34)
//   M - Yr = [q - yr; qd - yrd; -D0^-1 (C0 qd + G0) - yrdd]
//
// Pi = int_0^tau_r T(tau)^T Q T(tau) dtau with T = [I, tau I, tau^2/2 I] (eq. 32), derived
// here term by term (the paper's printed matrix has a garbled third row):
//   Pi_ij = Q int_0^tau_r c_i c_j dtau, c = (1, tau, tau^2/2):
//   [tau_r,      tau_r^2/2,  tau_r^3/6 ]
//   [tau_r^2/2,  tau_r^3/3,  tau_r^4/8 ]   (each entry times Q)
//   [tau_r^3/6,  tau_r^4/8,  tau_r^5/20]
// With R = 0 the law reduces to (30): Pi3^-1 Pi2^T = [10/(3 tau_r^2), 5/(2 tau_r)].
#pragma once

#include "blocks/arm/arm_law.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class NmpcGeneralLaw final : public model::ArmLawBlock {
 public:
  struct Settings {
    Eigen::MatrixXd Q, R;
    double tau_r;
    std::optional<double> tau_u;
    nlohmann::json model;
  };
  explicit NmpcGeneralLaw(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  bool has_jacobian() const override { return model_->has_derivatives(); }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

  // The 3n x 3n matrix Pi of eq. (32) for weight Q (n x n) and horizon tau_r.
  static Eigen::MatrixXd pi_matrix(const Eigen::MatrixXd& Q, double tau_r);

 private:
  Eigen::MatrixXd Pi2t_, Pi3_, Rtu_;
  struct Work {  // per run
    explicit Work(Eigen::Index k)
        : Dinv(k, k), A(k, k), Pi3M(k, k), dM(k, k), err(2 * k), rhs(k), up(k), v1(k), v2(k), v3(k), v4(k), llt_a(k) {}
    Eigen::MatrixXd Dinv, A, Pi3M, dM;
    Eigen::VectorXd err, rhs, up, v1, v2, v3, v4;
    Eigen::LLT<Eigen::MatrixXd> llt_a;
  };
  // u + eta into w.up, leaving D0^-1, rhs, Pi3 D0^-1, A's factor (w) and h (ws).
  void solve(const Context& ctx, model::ArmWorkspace& ws, Work& w) const;
  ScratchIndex<Work> work_;
};

}  // namespace blocksim::blocks
