#include "blocks/model/rigid_arm_model.hpp"

#include "blocks/model/two_link_model.hpp"
#include "framework/params.hpp"

namespace blocksim::model {

void bias_torques(const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q,
                  const Eigen::Ref<const Eigen::VectorXd>& qd, ArmWorkspace& ws) {
  m.coriolis(q, qd, ws.C);
  m.gravity(q, ws.G);
  ws.h.noalias() = ws.C * qd;
  ws.h += ws.G;
}

void forward_dynamics(const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& qd,
                      const Eigen::Ref<const Eigen::VectorXd>& tau, ArmWorkspace& ws,
                      Eigen::Ref<Eigen::VectorXd> qdd) {
  m.inertia(q, ws.D);
  bias_torques(m, q, qd, ws);
  ws.llt.compute(ws.D);
  qdd = tau - ws.h;
  ws.llt.solveInPlace(qdd);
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
