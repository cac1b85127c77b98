// The rigid-arm model every arm-aware block uses: D(q), C(q, qd), G(q) of
//
//     D(q) qdd + C(q, qd) qd + G(q) = tau
//
// behind one interface for an n-joint arm. The plant, the observer and the control laws
// all go through it (laws and observers with the nominal parameters, the plant possibly
// with the true ones); no block re-derives the equations. A new arm (n-link planar, loaded
// from a URDF) implements RigidArmModel and registers a name in make_arm_model().
//
// Model and workspace are kept apart: the model is immutable, ArmWorkspace holds scratch
// matrices sized once, so the dynamics allocate nothing per call.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <memory>
#include <string>

namespace blocksim::model {

// Joint limits read from a model's description (a URDF): +-inf / 0 where not given.
struct JointLimits {
  Eigen::VectorXd lower, upper;  // position [rad or m]
  Eigen::VectorXd effort;        // |tau| bound [N m or N], 0: none given
  Eigen::VectorXd velocity;      // |qd| bound, 0: none given
};

class RigidArmModel {
 public:
  // Per-run scratch of a model whose dynamics keep buffers (KDL's solvers do): made once per
  // workspace by make_scratch(), so that the model itself stays immutable and shareable
  // between runs on several threads. Models without such state return null.
  struct Scratch {
    virtual ~Scratch() = default;
  };
  virtual std::unique_ptr<Scratch> make_scratch() const { return nullptr; }

  virtual ~RigidArmModel() = default;
  virtual int dof() const = 0;
  // D(q), h(q, qd) = C(q, qd) qd + G(q) and G(q). `s` is a scratch of this model's
  // make_scratch() (the blocks pass their workspace's); null makes a temporary one, which
  // allocates for a model that needs one (tests, setup code).
  void inertia(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::MatrixXd> D, Scratch* s = nullptr) const;
  void bias(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
            Eigen::Ref<Eigen::VectorXd> h, Scratch* s = nullptr) const;
  void gravity(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> G, Scratch* s = nullptr) const;
  // D(q) and h(q, qd) at once (what the blocks need on every evaluation): a model may share
  // the work of the two (the two-link model's sin q2 and cos q2).
  void inertia_and_bias(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                        Eigen::Ref<Eigen::MatrixXd> D, Eigen::Ref<Eigen::VectorXd> h, Scratch* s = nullptr) const;
  virtual std::string describe() const = 0;
  // Limits from the model's description, or null (the two-link model has none).
  virtual const JointLimits* joint_limits() const { return nullptr; }

  // Partial derivatives, for the blocks' Jacobians (framework/solve/jacobian.hpp). A model that
  // has them says so; blocks built on a model without them are differenced by the engine
  // over their own states and inputs instead.
  virtual bool has_derivatives() const { return false; }
  // dD/dq_k.
  virtual void inertia_derivative(const Eigen::Ref<const Eigen::VectorXd>& q, int k,
                                  Eigen::Ref<Eigen::MatrixXd> dD) const;
  // dh/dq and dh/dqd of the bias torques h = C(q, qd) qd + G(q).
  virtual void bias_derivatives(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                                Eigen::Ref<Eigen::MatrixXd> dh_dq, Eigen::Ref<Eigen::MatrixXd> dh_dqd) const;

 protected:
  // Runs f with the caller's scratch, or with a temporary one when it gave none.
  template <class F>
  void with_scratch(Scratch* s, F&& f) const {
    if (s) return f(s);
    const auto tmp = make_scratch();
    f(tmp.get());
  }
  virtual void calc_inertia(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::MatrixXd> D,
                            Scratch* s) const = 0;
  virtual void calc_bias(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& qd,
                         Eigen::Ref<Eigen::VectorXd> h, Scratch* s) const = 0;
  virtual void calc_gravity(const Eigen::Ref<const Eigen::VectorXd>& q, Eigen::Ref<Eigen::VectorXd> G,
                            Scratch* s) const = 0;
  // By default calc_inertia, then calc_bias.
  virtual void calc_inertia_and_bias(const Eigen::Ref<const Eigen::VectorXd>& q,
                                     const Eigen::Ref<const Eigen::VectorXd>& qd, Eigen::Ref<Eigen::MatrixXd> D,
                                     Eigen::Ref<Eigen::VectorXd> h, Scratch* s) const {
    calc_inertia(q, D, s);
    calc_bias(q, qd, h, s);
  }
};

// The last D(q) and h(q, qd) one model gave, with the q and qd they are of: blocks that
// evaluate the same model at the same point in one right-hand side (the high-gain
// observer and the control law, both at the estimate) share one in a run context
// (declare_shared_scratch with arm_memo_key), and the second evaluation is a copy. D and
// h are functions of q and qd alone, so a hit compares their bits and nothing else.
struct ArmEvalMemo {
  explicit ArmEvalMemo(int n) : q(n), qd(n), D(n, n), h(n) {}
  Eigen::VectorXd q, qd;
  Eigen::MatrixXd D;
  Eigen::VectorXd h;
  bool valid = false;
  long hits = 0;  // evaluations saved (tests read it)
};
// The key under which blocks share an ArmEvalMemo: the model's JSON, so equal models
// share one.
std::string arm_memo_key(const nlohmann::json& model);

// Scratch storage for the dynamics of one model, sized once (with the model's own scratch).
struct ArmWorkspace {
  explicit ArmWorkspace(const RigidArmModel& m) : ArmWorkspace(m.dof()) { scratch = m.make_scratch(); }
  explicit ArmWorkspace(int n) : D(n, n), h(n), tmp(n), llt(n) {}
  Eigen::MatrixXd D;
  Eigen::VectorXd h, tmp;
  Eigen::LLT<Eigen::MatrixXd> llt;
  std::unique_ptr<RigidArmModel::Scratch> scratch;
  // When set (with_memo), inertia_and_bias looks here first and leaves its result here.
  ArmEvalMemo* memo = nullptr;
};

// The workspace with the (shared) memo linked: blocks fetch both from their context and
// join them here, at every use, so that every evaluation through the workspace can hit.
inline ArmWorkspace& with_memo(ArmWorkspace& ws, ArmEvalMemo& memo) {
  ws.memo = &memo;
  return ws;
}

// Scratch storage for the partial derivatives of the dynamics, sized once.
struct ArmDerivativeWorkspace {
  explicit ArmDerivativeWorkspace(int n)
      : dD(n, n), dh_dq(n, n), dh_dqd(n, n), Minv(n, n), M(n, n), col(n), col2(n), llt(n) {}
  Eigen::MatrixXd dD, dh_dq, dh_dqd, Minv, M;
  Eigen::VectorXd col, col2;
  Eigen::LLT<Eigen::MatrixXd> llt;
};

// Inverts the symmetric positive definite D into Dinv (closed form for n <= 2).
void invert_spd(const Eigen::Ref<const Eigen::MatrixXd>& D, Eigen::LLT<Eigen::MatrixXd>& llt,
                Eigen::Ref<Eigen::MatrixXd> Dinv);

// Partial derivatives of the forward dynamics with joint friction,
//
//     qdd = D(q)^-1 (tau - h(q, qd) - Fr(qd)),
//
// at a point where qdd is already known (forward_dynamics, StickSlip::accelerations), D = D(q)
// given. `friction_slope` is dFr_i/dqd_i (size 0: no friction). With `modes` (stick-slip, may
// be null) a stuck joint (mode 0) is held: its rows of every derivative are zero and its
// acceleration does not enter the others' (StickSlip's reduced system).
void forward_dynamics_derivatives(const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q,
                                  const Eigen::Ref<const Eigen::VectorXd>& qd,
                                  const Eigen::Ref<const Eigen::MatrixXd>& D,
                                  const Eigen::Ref<const Eigen::VectorXd>& qdd,
                                  const Eigen::Ref<const Eigen::VectorXd>& friction_slope, const int* modes,
                                  ArmDerivativeWorkspace& w, Eigen::Ref<Eigen::MatrixXd> dqdd_dq,
                                  Eigen::Ref<Eigen::MatrixXd> dqdd_dqd, Eigen::Ref<Eigen::MatrixXd> dqdd_dtau);

// Solves D v = b in place for a symmetric positive definite D: closed form for n <= 2
// (the two-link arm's case, where a general factorisation costs more than the maths),
// `llt` (sized n) otherwise.
void solve_spd(const Eigen::Ref<const Eigen::MatrixXd>& D, Eigen::LLT<Eigen::MatrixXd>& llt,
               Eigen::Ref<Eigen::VectorXd> b);
// solve_spd's closed form for n = 2, on any 2x2 matrix and 2-vector (fixed-size storage on
// the two-link hot paths: the same operations, the same bits).
template <class Mat, class Vec>
inline void solve_spd2(const Mat& D, Vec& b) {
  const double det = D(0, 0) * D(1, 1) - D(0, 1) * D(1, 0);
  const double b0 = b[0], b1 = b[1];
  b[0] = (D(1, 1) * b0 - D(0, 1) * b1) / det;
  b[1] = (D(0, 0) * b1 - D(1, 0) * b0) / det;
}

// D(q) into ws.D and h(q, qd) = C(q, qd) qd + G(q) (Coriolis, centripetal and gravity
// torques) into ws.h; copied from ws.memo when it holds this q and qd.
void inertia_and_bias(const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& qd, ArmWorkspace& ws);

// qdd = D(q)^-1 (tau - C(q, qd) qd - G(q)). Leaves D, its factor and h in `ws`.
void forward_dynamics(const RigidArmModel& m, const Eigen::Ref<const Eigen::VectorXd>& q,
                      const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& tau,
                      ArmWorkspace& ws, Eigen::Ref<Eigen::VectorXd> qdd);

// Makes a model from a JSON object {"type": "two_link", ...parameters}; missing
// parameters take the nominal values of the paper. `j` is the block's settings member: a
// problem is rejected there (blocksim::reject), at the path of the bad value inside it.
std::unique_ptr<RigidArmModel> make_arm_model(const nlohmann::json& j);

}  // namespace blocksim::model
