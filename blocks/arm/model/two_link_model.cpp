#include "blocks/arm/model/two_link_model.hpp"

#include <cmath>

namespace blocksim::model {

ParamList<TwoLinkParams> two_link_param_list() {
  const TwoLinkParams d;
  ParamList<TwoLinkParams> p;
  p.add(&TwoLinkParams::m1, ParamSpec::number("m1", d.m1, "mass of link 1 [kg]").positive());
  p.add(&TwoLinkParams::l1, ParamSpec::number("l1", d.l1, "length of link 1 [m]").positive());
  p.add(&TwoLinkParams::lc1, ParamSpec::number("lc1", d.lc1, "joint 1 to centre of mass of link 1 [m]").nonnegative());
  p.add(&TwoLinkParams::I1,
        ParamSpec::number("I1", d.I1, "inertia of link 1 about its centre of mass [kg m^2]").positive());
  p.add(&TwoLinkParams::m2, ParamSpec::number("m2", d.m2, "mass of link 2 [kg]").positive());
  p.add(&TwoLinkParams::l2, ParamSpec::number("l2", d.l2, "length of link 2 [m]").positive());
  p.add(&TwoLinkParams::lc2, ParamSpec::number("lc2", d.lc2, "joint 2 to centre of mass of link 2 [m]").nonnegative());
  p.add(&TwoLinkParams::I2,
        ParamSpec::number("I2", d.I2, "inertia of link 2 about its centre of mass [kg m^2]").positive());
  p.add(&TwoLinkParams::g, ParamSpec::number("g", d.g, "gravitational acceleration [m/s^2]"));
  return p;
}

namespace {
// D(q) from c2 = cos q2, and h(q, qd) from s2 = sin q2: the expressions of calc_inertia and
// calc_bias, shared with calc_inertia_and_bias and inertia_and_bias2 (the same bits
// whichever is called, in dynamic or fixed-size storage).
template <class Mat>
void inertia_from(const TwoLinkParams& p, double c2, Mat& D) {
  D(0, 0) = p.m1 * p.lc1 * p.lc1 + p.m2 * (p.l1 * p.l1 + p.lc2 * p.lc2 + 2 * p.l1 * p.lc2 * c2) + p.I1 + p.I2;
  D(0, 1) = D(1, 0) = p.m2 * (p.lc2 * p.lc2 + p.l1 * p.lc2 * c2) + p.I2;
  D(1, 1) = p.m2 * p.lc2 * p.lc2 + p.I2;
}

template <class In, class Vec>
void bias_from(const TwoLinkParams& p, double s2, const In& q, const In& qd, Vec& h) {
  // C qd + G written out: h1 = -hs (2 qd1 qd2 + qd2^2) + G1, h2 = hs qd1^2 + G2.
  const double hs = p.m2 * p.l1 * p.lc2 * s2;
  const double c12 = std::cos(q[0] + q[1]);
  const double g2 = p.m2 * p.lc2 * p.g * c12;
  const double g1 = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g * std::cos(q[0]) + g2;
  h[0] = (-hs * qd[1] * qd[0] + -hs * (qd[0] + qd[1]) * qd[1]) + g1;
  h[1] = hs * qd[0] * qd[0] + g2;
}
}  // namespace

void TwoLinkModel::calc_inertia(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::MatrixXd> D,
                                Scratch*) const {
  inertia_from(p_, std::cos(q[1]), D);
}

void TwoLinkModel::calc_inertia_and_bias(const Eigen::Ref<const Eigen::VectorXd>& q,
                                         const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Ref<Eigen::MatrixXd> D,
                                         Eigen::Ref<Eigen::VectorXd> h, Scratch*) const {
  const double s2 = std::sin(q[1]), c2 = std::cos(q[1]);  // one sincos
  inertia_from(p_, c2, D);
  bias_from(p_, s2, q, qd, h);
}

void TwoLinkModel::inertia_and_bias2(const double* q, const double* qd, Eigen::Matrix2d& D, Eigen::Vector2d& h) const {
  const double s2 = std::sin(q[1]), c2 = std::cos(q[1]);
  inertia_from(p_, c2, D);
  bias_from(p_, s2, q, qd, h);
}

void TwoLinkModel::coriolis(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                            Eigen::Ref<Eigen::MatrixXd> C) const {
  const double hs = p_.m2 * p_.l1 * p_.lc2 * std::sin(q[1]);
  C(0, 0) = -hs * qd[1];
  C(0, 1) = -hs * (qd[0] + qd[1]);
  C(1, 0) = hs * qd[0];
  C(1, 1) = 0.0;
}

void TwoLinkModel::calc_bias(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                             Eigen::Ref<Eigen::VectorXd> h, Scratch*) const {
  bias_from(p_, std::sin(q[1]), q, qd, h);
}

void TwoLinkModel::calc_gravity(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> G,
                                Scratch*) const {
  const auto& p = p_;
  const double c12 = std::cos(q[0] + q[1]);
  G[0] = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g * std::cos(q[0]) + p.m2 * p.lc2 * p.g * c12;
  G[1] = p.m2 * p.lc2 * p.g * c12;
}

void TwoLinkModel::inertia_derivative(const Eigen::Ref<const Eigen::VectorXd>& q, int k,
                                      Eigen::Ref<Eigen::MatrixXd> dD) const {
  dD.setZero();
  if (k != 1) return;
  const double s = p_.m2 * p_.l1 * p_.lc2 * std::sin(q[1]);
  dD(0, 0) = -2 * s;
  dD(0, 1) = dD(1, 0) = -s;
}

void TwoLinkModel::bias_derivatives(const Eigen::Ref<const Eigen::VectorXd>& q,
                                    const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Ref<Eigen::MatrixXd> dh_dq,
                                    Eigen::Ref<Eigen::MatrixXd> dh_dqd) const {
  const auto& p = p_;
  const double hs = p.m2 * p.l1 * p.lc2 * std::sin(q[1]), hc = p.m2 * p.l1 * p.lc2 * std::cos(q[1]);
  const double a = (p.m1 * p.lc1 + p.m2 * p.l1) * p.g, b = p.m2 * p.lc2 * p.g;
  const double s1 = std::sin(q[0]), s12 = std::sin(q[0] + q[1]);
  dh_dq(0, 0) = -a * s1 - b * s12;
  dh_dq(0, 1) = -hc * (2 * qd[0] * qd[1] + qd[1] * qd[1]) - b * s12;
  dh_dq(1, 0) = -b * s12;
  dh_dq(1, 1) = hc * qd[0] * qd[0] - b * s12;
  dh_dqd(0, 0) = -2 * hs * qd[1];
  dh_dqd(0, 1) = -2 * hs * (qd[0] + qd[1]);
  dh_dqd(1, 0) = 2 * hs * qd[0];
  dh_dqd(1, 1) = 0.0;
}

std::string TwoLinkModel::describe() const {
  const auto& p = p_;
  return "two_link(m1=" + fmt_number(p.m1) + ", m2=" + fmt_number(p.m2) + ", lc2=" + fmt_number(p.lc2) +
         ", I2=" + fmt_number(p.I2) + ")";
}

}  // namespace blocksim::model
