#include "blocks/model/arm_law.hpp"

namespace blocksim::model {

ParamSpec nominal_model_param() {
  return ParamSpec::object("model", {{"type", "two_link"}},
                           "nominal arm model {\"type\": \"two_link\", m1, l1, lc1, I1, m2, l2, lc2, I2, g}; "
                           "missing values are the paper's nominal ones");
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

void computed_torque(const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q,
                     const Eigen::Ref<const Eigen::VectorXd>& qd,
                     const Eigen::Ref<const Eigen::VectorXd>& yr,
                     const Eigen::Ref<const Eigen::VectorXd>& yrd,
                     const Eigen::Ref<const Eigen::VectorXd>& yrdd,
                     const Eigen::Ref<const Eigen::VectorXd>& eta, const Eigen::VectorXd& K1,
                     const Eigen::VectorXd& K2, ArmWorkspace& ws, Eigen::Ref<Eigen::VectorXd> u) {
  m.inertia(q, ws.D);
  bias_torques(m, q, qd, ws);
  // v = yr'' - K2 (qd - yr') - K1 (q - yr)                                  (eq. 16)
  ws.tmp = yrdd - K2.cwiseProduct(qd - yrd) - K1.cwiseProduct(q - yr);
  // u = D0 (v + D0^-1 (C0 qd + G0)) - eta = D0 v + h - eta                   (eq. 15, 36)
  u = ws.D.lazyProduct(ws.tmp);
  u += ws.h - eta;
}

ArmLawBlock::ArmLawBlock(const nlohmann::json& model, bool with_yrdd, bool with_eta)
    : model_(make_arm_model(model)) {
  ws_ = declare_scratch([n = model_->dof()] { return ArmWorkspace(n); });
  const int k = model_->dof();
  q_ = declare_input("q", k, "n: position (measured or estimated)");
  qd_ = declare_input("qd", k, "n: velocity (measured or estimated)");
  yr_ = declare_input("yr", k, "n");
  yrd_ = declare_input("yrd", k, "n");
  if (with_yrdd) yrdd_ = declare_input("yrdd", k, "n");
  if (with_eta) eta_ = declare_input("eta", k, "n: uncertainty estimate", true);
}

}  // namespace blocksim::model
