#include "blocks/model/rigid_arm_model.hpp"

#include "blocks/model/two_link_model.hpp"
#include "framework/param_list.hpp"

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

std::unique_ptr<RigidArmModel> make_arm_model(const nlohmann::json& j) {
  if (!j.is_object()) reject(j, "must be an object {\"type\": \"two_link\", ...}");
  const std::string type = j.value("type", std::string("two_link"));
  if (type != "two_link") reject(j, ": unknown arm model type \"" + type + "\" (known: two_link)");
  nlohmann::json rest = j;
  rest.erase("type");
  Diagnostics d;
  const ParamList<TwoLinkParams> list = two_link_param_list();
  auto p = Params::validate(list.specs(), rest, "", d);
  if (!p) {
    const Diagnostic& first = d.items().front();
    reject_at(j, first.path, ": " + first.message);
  }
  return std::make_unique<TwoLinkModel>(list.fill(*p));
}

}  // namespace blocksim::model
