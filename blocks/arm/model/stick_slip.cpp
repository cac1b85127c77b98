#include "blocks/arm/model/stick_slip.hpp"

#include "blocks/arm/model/rigid_arm_model.hpp"

#include <cmath>

namespace blocksim::model {

StickSlip::StickSlip(Eigen::VectorXd Fc, Eigen::VectorXd Fv) : fc_(std::move(Fc)), fv_(std::move(Fv)) {}

Eigen::VectorXi StickSlip::initial_modes(const Eigen::Ref<const Eigen::VectorXd>& qd0) const {
  Eigen::VectorXi m(qd0.size());
  for (Eigen::Index i = 0; i < qd0.size(); ++i) m[i] = sgn(qd0[i]);
  return m;
}

std::vector<std::string> StickSlip::zero_crossing_names(const std::string& joint) const {
  std::vector<std::string> names;
  for (int i = 0; i < size(); ++i) {
    const std::string j = joint + std::to_string(i);
    names.push_back(j + ": qd=0 or f=+Fc");
    names.push_back(j + ": f=-Fc");
  }
  return names;
}

void StickSlip::accelerations(const Eigen::Ref<const Eigen::MatrixXd>& D, const Eigen::Ref<const Eigen::VectorXd>& r,
                              const Eigen::Ref<const Eigen::VectorXd>& qd, const int* modes,
                              Eigen::Ref<Eigen::VectorXd> qdd, Eigen::Ref<Eigen::VectorXd> f, Workspace& ws) const {
  const Eigen::Index n = r.size();
  f.setZero();
  qdd = r - fv_.cwiseProduct(qd);
  if (!modes) {
    // No stuck joint: D itself is the matrix (the right-hand side of a plant without
    // modes, on every evaluation: no copy of D).
    for (Eigen::Index i = 0; i < n; ++i) qdd[i] -= fc_[i] * sgn(qd[i]);
    solve_spd(D, ws.llt, qdd);
    return;
  }
  ws.M = D;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (modes[i] != 0) {
      qdd[i] -= fc_[i] * modes[i];
    } else {
      // Held at qdd_i = 0: replace its row and column by the identity's (stays SPD); the
      // dropped column multiplies qdd_i = 0, so the other rows are unchanged.
      ws.M.row(i).setZero();
      ws.M.col(i).setZero();
      ws.M(i, i) = 1.0;
      qdd[i] = 0.0;
    }
  }
  solve_spd(ws.M, ws.llt, qdd);
  for (Eigen::Index i = 0; i < n; ++i)
    if (modes[i] == 0) f[i] = r[i] - fv_[i] * qd[i] - D.row(i).dot(qdd);
}

void StickSlip::zero_crossings(const Eigen::Ref<const Eigen::VectorXd>& qd, const int* modes,
                               const Eigen::Ref<const Eigen::VectorXd>& f, Eigen::Ref<Eigen::VectorXd> g) const {
  for (Eigen::Index i = 0; i < qd.size(); ++i) {
    if (modes[i] != 0) {
      g[2 * i] = qd[i];
      g[2 * i + 1] = 1.0;  // unused while sliding
    } else {
      g[2 * i] = f[i] - fc_[i];
      g[2 * i + 1] = f[i] + fc_[i];
    }
  }
}

bool StickSlip::update(const Evaluate& eval, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                       Eigen::Ref<Eigen::VectorXd> qd) const {
  const int n = size();
  Eigen::MatrixXd D(n, n);
  Eigen::VectorXd r(n), qdd(n), f(n), trial(n);
  Workspace ws(n);  // events are rare: this path may allocate
  std::vector<int> none(static_cast<std::size_t>(2 * n), 0);
  bool changed = false;
  // Joints change each other's holding torque: settle them together.
  for (int pass = 0; pass <= n; ++pass) {
    bool any = false;
    for (int i = 0; i < n; ++i) {
      if (modes[i] == 0 && qd[i] != 0.0) {  // moving, so not stuck: slide with the motion
        modes[i] = sgn(qd[i]);
        any = true;
        continue;
      }
      const int m = modes[i];
      const bool velocity_event = m != 0 && (crossed[2 * i] != 0 || qd[i] * m <= 0);
      const bool breakaway_event = m == 0 && (crossed[2 * i] != 0 || crossed[2 * i + 1] != 0);
      if (m != 0 && !velocity_event) continue;
      // Tentatively stuck: can the friction hold it?
      std::vector<int> tm(modes.data(), modes.data() + n);
      tm[static_cast<std::size_t>(i)] = 0;
      trial = qd;
      trial[i] = 0.0;
      eval(trial, D, r);
      accelerations(D, r, trial, tm.data(), qdd, f, ws);
      int next = 0;
      if (std::abs(f[i]) > fc_[i] || (breakaway_event && std::abs(f[i]) >= fc_[i] * (1 - 1e-9)))
        next = f[i] > 0 ? 1 : -1;
      if (next == 0 && qd[i] != 0.0) {
        qd[i] = 0.0;  // it sticks: the velocity is held at exactly zero
        any = true;
      }
      if (next != modes[i]) {
        modes[i] = next;
        any = true;
      }
    }
    changed = changed || any;
    if (!any) break;
    crossed = none.data();  // later passes: only the values decide
  }
  return changed;
}

}  // namespace blocksim::model
