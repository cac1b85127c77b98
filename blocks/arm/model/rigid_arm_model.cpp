#include "blocks/arm/model/rigid_arm_model.hpp"

#include <cstring>

#include "blocks/arm/model/two_link_model.hpp"
#include "blocks/arm/model/urdf_model.hpp"
#include "framework/core/param_list.hpp"

#include <stdexcept>

namespace blocksim::model {

void solve_spd(const Eigen::Ref<const Eigen::MatrixXd>& D, Eigen::LLT<Eigen::MatrixXd>& llt,
               Eigen::Ref<Eigen::VectorXd> b) {
  if (D.rows() == 1) {
    b[0] /= D(0, 0);
  } else if (D.rows() == 2) {
    solve_spd2(D, b);
  } else {
    llt.compute(D);
    llt.solveInPlace(b);
  }
}

void RigidArmModel::inertia(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::MatrixXd> D,
                            Scratch* s) const {
  with_scratch(s, [&](Scratch* w) { calc_inertia(q, D, w); });
}

void RigidArmModel::bias(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                         Eigen::Ref<Eigen::VectorXd> h, Scratch* s) const {
  with_scratch(s, [&](Scratch* w) { calc_bias(q, qd, h, w); });
}

void RigidArmModel::gravity(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> G,
                            Scratch* s) const {
  with_scratch(s, [&](Scratch* w) { calc_gravity(q, G, w); });
}

void RigidArmModel::inertia_and_bias(const Eigen::Ref<const Eigen::VectorXd>& q,
                                     const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Ref<Eigen::MatrixXd> D,
                                     Eigen::Ref<Eigen::VectorXd> h, Scratch* s) const {
  with_scratch(s, [&](Scratch* w) { calc_inertia_and_bias(q, qd, D, h, w); });
}

void RigidArmModel::inertia_derivative(const Eigen::Ref<const Eigen::VectorXd>&, int,
                                       Eigen::Ref<Eigen::MatrixXd>) const {
  throw std::logic_error(describe() + ": the model has no partial derivatives");
}

void RigidArmModel::bias_derivatives(const Eigen::Ref<const Eigen::VectorXd>&, const Eigen::Ref<const Eigen::VectorXd>&,
                                     Eigen::Ref<Eigen::MatrixXd>, Eigen::Ref<Eigen::MatrixXd>) const {
  throw std::logic_error(describe() + ": the model has no partial derivatives");
}

void invert_spd(const Eigen::Ref<const Eigen::MatrixXd>& D, Eigen::LLT<Eigen::MatrixXd>& llt,
                Eigen::Ref<Eigen::MatrixXd> Dinv) {
  if (D.rows() == 1) {
    Dinv(0, 0) = 1.0 / D(0, 0);
  } else if (D.rows() == 2) {
    const double det = D(0, 0) * D(1, 1) - D(0, 1) * D(1, 0);
    Dinv(0, 0) = D(1, 1) / det;
    Dinv(1, 1) = D(0, 0) / det;
    Dinv(0, 1) = -D(0, 1) / det;
    Dinv(1, 0) = -D(1, 0) / det;
  } else {
    llt.compute(D);
    Dinv.setIdentity();
    llt.solveInPlace(Dinv);
  }
}

void forward_dynamics_derivatives(const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q,
                                  const Eigen::Ref<const Eigen::VectorXd>& qd,
                                  const Eigen::Ref<const Eigen::MatrixXd>& D,
                                  const Eigen::Ref<const Eigen::VectorXd>& qdd,
                                  const Eigen::Ref<const Eigen::VectorXd>& friction_slope, const int* modes,
                                  ArmDerivativeWorkspace& w, Eigen::Ref<Eigen::MatrixXd> dqdd_dq,
                                  Eigen::Ref<Eigen::MatrixXd> dqdd_dqd, Eigen::Ref<Eigen::MatrixXd> dqdd_dtau) {
  const Eigen::Index n = q.size();
  auto held = [&](Eigen::Index i) { return modes && modes[i] == 0; };
  // M: D with a held joint's row and column replaced by the identity's (StickSlip does the
  // same); its inverse maps the free rows' torques to the free accelerations.
  w.M = D;
  for (Eigen::Index i = 0; i < n; ++i)
    if (held(i)) {
      w.M.row(i).setZero();
      w.M.col(i).setZero();
      w.M(i, i) = 1.0;
    }
  invert_spd(w.M, w.llt, w.Minv);
  m.bias_derivatives(q, qd, w.dh_dq, w.dh_dqd);
  // d qdd = M^-1 (d tau - d h - d Fr - dD qdd) on the free rows (a held column of dD
  // multiplies qdd_i = 0; M^-1 keeps a held row's entries out of the free ones), zero on
  // the held rows.
  for (Eigen::Index k = 0; k < n; ++k) {
    m.inertia_derivative(q, static_cast<int>(k), w.dD);
    w.col.noalias() = w.dD.lazyProduct(qdd);
    w.col += w.dh_dq.col(k);
    w.col = -w.col;
    dqdd_dq.col(k).noalias() = w.Minv.lazyProduct(w.col);
    w.col = -w.dh_dqd.col(k);
    if (friction_slope.size() > 0) w.col[k] -= friction_slope[k];
    dqdd_dqd.col(k).noalias() = w.Minv.lazyProduct(w.col);
  }
  dqdd_dtau = w.Minv;
  for (Eigen::Index i = 0; i < n; ++i)
    if (held(i)) {
      dqdd_dq.row(i).setZero();
      dqdd_dqd.row(i).setZero();
      dqdd_dtau.row(i).setZero();
    }
}

std::string arm_memo_key(const nlohmann::json& model) { return "arm model " + model.dump(); }

namespace {
bool same_bits(const Eigen::Ref<const Eigen::VectorXd>& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(b.size())) == 0;
}
}  // namespace

void inertia_and_bias(const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& qd, ArmWorkspace& ws) {
  // The workspace and the memo are sized for the model (the memo's key is the model), and
  // q for its joints; a memo of another size is not used. Raw copies: Eigen's dynamic-size
  // assignments (a resize test each) cost more than the copies on a two-link arm.
  ArmEvalMemo* memo = ws.memo && ws.memo->q.size() == q.size() ? ws.memo : nullptr;
  const auto n = static_cast<std::size_t>(q.size());
  const std::size_t vec = sizeof(double) * n, mat = vec * n;
  if (memo && memo->valid && same_bits(q, memo->q) && same_bits(qd, memo->qd)) {
    std::memcpy(ws.D.data(), memo->D.data(), mat);
    std::memcpy(ws.h.data(), memo->h.data(), vec);
    ++memo->hits;
    return;
  }
  m.inertia_and_bias(q, qd, ws.D, ws.h, ws.scratch.get());
  if (!memo) return;
  std::memcpy(memo->q.data(), q.data(), vec);
  std::memcpy(memo->qd.data(), qd.data(), vec);
  std::memcpy(memo->D.data(), ws.D.data(), mat);
  std::memcpy(memo->h.data(), ws.h.data(), vec);
  memo->valid = true;
}

void forward_dynamics(const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& tau,
                      ArmWorkspace& ws, Eigen::Ref<Eigen::VectorXd> qdd) {
  inertia_and_bias(m, q, qd, ws);
  qdd = tau - ws.h;
  solve_spd(ws.D, ws.llt, qdd);
}

std::unique_ptr<RigidArmModel> make_arm_model(const nlohmann::json& j) {
  if (!j.is_object()) reject(j, "must be an object {\"type\": \"two_link\", ...}");
  const std::string type = j.value("type", std::string("two_link"));
  if (type == "urdf") return make_urdf_arm_model(j);
  if (type != "two_link") reject(j, ": unknown arm model type \"" + type + "\" (known: two_link, urdf)");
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
