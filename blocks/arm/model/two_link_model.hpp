// The two-link planar arm of the paper's section 7 (Spong et al. 2006):
//
//   D11 = m1 lc1^2 + m2 (l1^2 + lc2^2 + 2 l1 lc2 cos q2) + I1 + I2
//   D12 = D21 = m2 (lc2^2 + l1 lc2 cos q2) + I2,      D22 = m2 lc2^2 + I2
//   C11 = -m2 l1 lc2 sin(q2) qd2,   C12 = -(qd1 + qd2) m2 l1 lc2 sin(q2)
//   C21 =  m2 l1 lc2 sin(q2) qd1,   C22 = 0
//   G1  = (m1 lc1 + m2 l1) g cos q1 + m2 lc2 g cos(q1 + q2),   G2 = m2 lc2 g cos(q1 + q2)
//
// Angles are measured from the horizontal (gravity acts through cos q). With h = C qd + G:
//
//   h1 = -m2 l1 lc2 sin(q2) (2 qd1 qd2 + qd2^2) + G1,   h2 = m2 l1 lc2 sin(q2) qd1^2 + G2
//
// whose partial derivatives (and D's, which depends on q2 only) are written out.
#pragma once

#include <vector>

#include "blocks/arm/model/rigid_arm_model.hpp"
#include "framework/core/param_list.hpp"

namespace blocksim::model {

struct TwoLinkParams {
  double m1 = 10.0, l1 = 1.0, lc1 = 0.5, I1 = 10.0 / 12.0;
  double m2 = 5.0, l2 = 1.0, lc2 = 0.5, I2 = 5.0 / 12.0;
  double g = 9.81;
};

// The parameters as ParamSpecs with the nominal values as defaults (the plant's params).
// The parameters m1 ... g, defaults the paper's values; a group of the arm plant's
// parameters and the parameters of a "model" object.
ParamList<TwoLinkParams> two_link_param_list();

class TwoLinkModel final : public RigidArmModel {
 public:
  explicit TwoLinkModel(const TwoLinkParams& p) : p_(p) {}
  int dof() const override { return 2; }
  // The Coriolis matrix of the paper's section 7 (h = C qd + G).
  void coriolis(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                Eigen::Ref<Eigen::MatrixXd> C) const;
  std::string describe() const override;
  bool has_derivatives() const override { return true; }
  void inertia_derivative(const Eigen::Ref<const Eigen::VectorXd>& q, int k,
                          Eigen::Ref<Eigen::MatrixXd> dD) const override;
  void bias_derivatives(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                        Eigen::Ref<Eigen::MatrixXd> dh_dq, Eigen::Ref<Eigen::MatrixXd> dh_dqd) const override;
  const TwoLinkParams& params() const { return p_; }
  // D(q) and h(q, qd) of calc_inertia_and_bias, in fixed-size storage and without the
  // virtual calls and the workspace: the plant's right-hand side (RigidArm's fast path) calls it on
  // every evaluation. The same expressions, the same bits.
  void inertia_and_bias2(const double* q, const double* qd, Eigen::Matrix2d& D, Eigen::Vector2d& h) const;

 protected:
  void calc_inertia(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::MatrixXd> D, Scratch*) const override;
  void calc_bias(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                 Eigen::Ref<Eigen::VectorXd> h, Scratch*) const override;
  void calc_gravity(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> G, Scratch*) const override;
  // sin q2 and cos q2 once for both.
  void calc_inertia_and_bias(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                             Eigen::Ref<Eigen::MatrixXd> D, Eigen::Ref<Eigen::VectorXd> h, Scratch*) const override;

 private:
  TwoLinkParams p_;
};

}  // namespace blocksim::model
