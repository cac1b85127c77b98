#include "blocks/model/arm_law.hpp"

namespace blocksim::model {

ParamSpec nominal_model_param() {
  return ParamSpec::object("model", {{"type", "two_link"}},
                           "nominal arm model {\"type\": \"two_link\", m1, l1, lc1, I1, m2, l2, lc2, I2, g}; "
                           "missing values are the paper's nominal ones");
}

std::vector<ParamSpec> nmpc_gain_params() {
  return {ParamSpec::number("tau_r", 1e-3, "prediction time tau_r [s]").positive(),
          ParamSpec::vector("K1", std::nullopt, "position gain (an element 0 also means the rule)")
              .nonnegative()
              .defaults_to("10 / (3 tau_r^2)"),
          ParamSpec::vector("K2", std::nullopt, "velocity gain (an element 0 also means the rule)")
              .nonnegative()
              .defaults_to("5 / (2 tau_r)")};
}

void nmpc_gains(const Params& p, int n, Eigen::VectorXd& K1, Eigen::VectorXd& K2) {
  const double tau = p.number("tau_r");
  K1 = p.was_given("K1") ? p.vector_of_size("K1", n, "one per joint of the model") : Eigen::VectorXd::Zero(n);
  K2 = p.was_given("K2") ? p.vector_of_size("K2", n, "one per joint of the model") : Eigen::VectorXd::Zero(n);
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

ArmLawBlock::ArmLawBlock(const Params& p, bool with_yrdd, bool with_eta)
    : model_(make_arm_model(p.object("model"), "model")) {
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
