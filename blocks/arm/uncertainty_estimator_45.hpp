// uncertainty_estimator_45: the estimator from the theory of guaranteed stability.
//   inputs:  q, qd (n) position and velocity (measured or estimated: the wiring decides);
//            yr, yrd (n) reference
//   outputs: eta_hat (n), no direct feedthrough (it is the state)
//   states:  eta_hat (n), zero initially
//
//   eta_hat' = Gamma^-1 (D0(q)^-1)^T B^T P [e; e'],  B = [0; I]        (eq. 43, 45)
//   P (2n x 2n, symmetric positive definite) is given, or solved from the Lyapunov
//   equation A1^T P + P A1 = -Q (eq. 39), A1 = [0 I; -K1 -K2], for a given Q.
#pragma once

#include "blocks/arm/arm_law.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class UncertaintyEstimator45 final : public model::ArmLawBlock {
 public:
  struct Settings {
    Given<Eigen::MatrixXd> P;
    std::optional<Eigen::MatrixXd> Q;
    Eigen::MatrixXd Gamma;
    model::NmpcGains gains;
    nlohmann::json model;
  };
  explicit UncertaintyEstimator45(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  bool has_jacobian() const override { return model_->has_derivatives(); }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();
  const Eigen::MatrixXd& P() const { return P_; }
  // The gains of A1 = [[0, I], [-K1, -K2]] in (38)-(39), and whether P was solved from Q.
  const Eigen::VectorXd& K1() const { return K1_; }
  const Eigen::VectorXd& K2() const { return K2_; }
  bool P_solved_from_Q() const { return from_q_; }

  // Solves A^T P + P A = -Q for P (A Hurwitz) by the Kronecker-product linear system.
  static Eigen::MatrixXd solve_lyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q);

 private:
  Eigen::MatrixXd P_, BtP_, Gamma_inv_;
  Eigen::VectorXd K1_, K2_;
  bool from_q_ = false;
  struct Work {  // per run
    explicit Work(Eigen::Index k) : ebar(2 * k), w(k) {}
    Eigen::VectorXd ebar, w;
  };
  ScratchIndex<Work> work_;
};

}  // namespace blocksim::blocks
