#include "blocks/model/rigid_arm_model.hpp"

#include "blocks/model/two_link_model.hpp"
#include "framework/params.hpp"

namespace blocksim::model {

void solve_spd(const Eigen::Ref<const Eigen::MatrixXd>& D, Eigen::LLT<Eigen::MatrixXd>& llt,
               Eigen::Ref<Eigen::VectorXd> b) {
  if (D.rows() == 1) {
    b[0] /= D(0, 0);
  } else if (D.rows() == 2) {
    const double det = D(0, 0) * D(1, 1) - D(0, 1) * D(1, 0);
    const double b0 = b[0], b1 = b[1];
    b[0] = (D(1, 1) * b0 - D(0, 1) * b1) / det;
    b[1] = (D(0, 0) * b1 - D(1, 0) * b0) / det;
  } else {
    llt.compute(D);
    llt.solveInPlace(b);
  }
}

void bias_torques(const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q,
                  const Eigen::Ref<const Eigen::VectorXd>& qd, ArmWorkspace& ws) {
  m.coriolis(q, qd, ws.C);
  m.gravity(q, ws.G);
  ws.h = ws.C.lazyProduct(qd);  // coefficient-wise: small matrices skip the GEMV kernel
  ws.h += ws.G;
}

void forward_dynamics(const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& qd,
                      const Eigen::Ref<const Eigen::VectorXd>& tau, ArmWorkspace& ws,
                      Eigen::Ref<Eigen::VectorXd> qdd) {
  m.inertia(q, ws.D);
  bias_torques(m, q, qd, ws);
  qdd = tau - ws.h;
  solve_spd(ws.D, ws.llt, qdd);
}

std::unique_ptr<RigidArmModel> make_arm_model(const nlohmann::json& j, const std::string& param) {
  if (!j.is_object()) Params::fail(param, param + " must be an object {\"type\": \"two_link\", ...}");
  const std::string type = j.value("type", std::string("two_link"));
  if (type != "two_link")
    Params::fail(param, param + ": unknown arm model type \"" + type + "\" (known: two_link)");
  nlohmann::json rest = j;
  rest.erase("type");
  Diagnostics d;
  auto p = Params::validate(two_link_param_specs(), rest, "", d);
  if (!p) {
    const Diagnostic& first = d.items().front();
    Params::fail(param + first.path, param + first.path + ": " + first.message);
  }
  return std::make_unique<TwoLinkModel>(two_link_params_from(*p));
}

}  // namespace blocksim::model
