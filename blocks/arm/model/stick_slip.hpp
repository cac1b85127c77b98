// Coulomb + viscous friction on n joints as modes (Karnopp-style stick-slip), shared by
// every plant with joint friction (the two-link arm, the sliding mass).
//
// The plant is  D qdd = r - Fr,  r = tau - h(q, qd) the torque before friction, D SPD.
// Each joint has a mode: sliding forward (+1), backward (-1), or stuck (0).
//   sliding:  Fr_i = Fc_i m_i + Fv_i qd_i;  zero crossing g = qd_i (it reached rest)
//   stuck:    qdd_i = 0 and qd_i = 0 are held; the friction f_i that holds the joint
//             follows from its row of D qdd = r - f; zero crossings f_i - Fc_i, f_i + Fc_i
//             (breakaway: it slides in the direction of f_i).
// At an event (and at the start) a joint whose velocity reached zero sticks when
// |f_i| <= Fc_i (its velocity is reset to exactly 0), else it slides on, in the direction
// of f_i: a reversal takes one event, never a chatter.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <functional>
#include <string>
#include <vector>

namespace blocksim::model {

// The sign of v: -1, 0 or 1 (the Coulomb law's direction, a stick-slip mode).
inline int sgn(double v) { return (v > 0) - (v < 0); }

class StickSlip {
 public:
  // Scratch of accelerations(): the owning block declares one per run (declare_scratch).
  struct Workspace {
    explicit Workspace(Eigen::Index n) : M(n, n), llt(n) {}
    Eigen::MatrixXd M;
    Eigen::LLT<Eigen::MatrixXd> llt;
  };

  StickSlip(Eigen::VectorXd Fc, Eigen::VectorXd Fv);
  int size() const { return static_cast<int>(fc_.size()); }
  bool active() const { return (fc_.array() > 0).any(); }
  const Eigen::VectorXd& Fc() const { return fc_; }
  const Eigen::VectorXd& Fv() const { return fv_; }

  // Initial modes for the initial velocities: sign(qd0).
  Eigen::VectorXi initial_modes(const Eigen::Ref<const Eigen::VectorXd>& qd0) const;
  // Two names per joint, for event statistics.
  std::vector<std::string> zero_crossing_names(const std::string& joint = "joint") const;

  // qdd under the modes (nullptr: no modes, Fc sign(qd) evaluated as is);
  // f = holding friction of stuck joints (0 elsewhere). qdd is not r or qd.
  void accelerations(const Eigen::Ref<const Eigen::MatrixXd>& D, const Eigen::Ref<const Eigen::VectorXd>& r,
                     const Eigen::Ref<const Eigen::VectorXd>& qd, const int* modes, Eigen::Ref<Eigen::VectorXd> qdd,
                     Eigen::Ref<Eigen::VectorXd> f, Workspace& ws) const;
  // 2 per joint, see above.
  void zero_crossings(const Eigen::Ref<const Eigen::VectorXd>& qd, const int* modes,
                      const Eigen::Ref<const Eigen::VectorXd>& f, Eigen::Ref<Eigen::VectorXd> g) const;

  // D(qd) and r(qd) of the plant at the current time and position, for update().
  using Evaluate = std::function<void(const Eigen::VectorXd& qd, Eigen::MatrixXd& D, Eigen::VectorXd& r)>;
  // Picks consistent modes, resetting the velocity of joints that stick. `crossed` has two
  // entries per joint (+1/-1/0). Returns true when anything changed.
  bool update(const Evaluate& eval, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
              Eigen::Ref<Eigen::VectorXd> qd) const;

 private:
  Eigen::VectorXd fc_, fv_;
};

}  // namespace blocksim::model
