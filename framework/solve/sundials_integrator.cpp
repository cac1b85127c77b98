// SUNDIALS 6.x behind the Integrator interface: CVODE (BDF, Adams) and ARKODE's ARKStep
// (DIRK/ESDIRK, ERK). With serial_vector_ops, the only file that includes a SUNDIALS
// header. One driver steps either package one internal step at a time; a small API struct
// per package says which function does what. Set-up follows each package's documented order; every call is
// checked.
#include <arkode/arkode_arkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunlinsol/sunlinsol_klu.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunmatrix/sunmatrix_sparse.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <type_traits>
#include <vector>

#include "framework/core/diagnostics.hpp"
#include "framework/solve/integrator.hpp"
#include "framework/core/params.hpp"
#include "framework/solve/serial_vector_ops.hpp"

namespace blocksim {
namespace {

template <class T>
T* check_ptr(T* p, const char* call) {
  if (!p) throw SimulationError(std::string("SUNDIALS: ") + call + " returned no memory");
  return p;
}

// Adds the time from its construction to its end to *total; does nothing (and reads no
// clock) when total is null. The profile's timer (SolverSettings::profile).
class ScopedTimer {
 public:
  explicit ScopedTimer(double* total) : total_(total) {
    if (total_) t0_ = std::chrono::steady_clock::now();
  }
  ~ScopedTimer() {
    if (total_) *total_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double* total_;
  std::chrono::steady_clock::time_point t0_;
};

// The values of a serial vector (every vector here is one: ours, and the package's clones
// of them). The header's macro rather than N_VGetArrayPointer: a call into the library per
// use, on the right-hand side's and the output's paths.
double* data_of(N_Vector v) { return NV_DATA_S(v); }

// Largest system the dense direct linear solver takes (a 200 MB matrix).
constexpr int kMaxDenseStates = 5000;

// What the driver calls in each package (the same calls under two prefixes).
struct CvodeApi {
  static int evolve(void* m, double tout, N_Vector y, double* t) { return CVode(m, tout, y, t, CV_ONE_STEP); }
  static int dky(void* m, double t, N_Vector y) { return CVodeGetDky(m, t, 0, y); }
  static int root_info(void* m, int* dirs) { return CVodeGetRootInfo(m, dirs); }
  static int current_time(void* m, double* t) { return CVodeGetCurrentTime(m, t); }
  static int last_step(void* m, double* h) { return CVodeGetLastStep(m, h); }
  static int current_step(void* m, double* h) { return CVodeGetCurrentStep(m, h); }
  static int err_weights(void* m, N_Vector w) { return CVodeGetErrWeights(m, w); }
  static int init_step(void* m, double h) { return CVodeSetInitStep(m, h); }
  static int stop_time(void* m, double t) { return CVodeSetStopTime(m, t); }
  static int max_nonlin_iters(void* m, int k) { return CVodeSetMaxNonlinIters(m, k); }
  static int nonlin_conv_coef(void* m, double c) { return CVodeSetNonlinConvCoef(m, c); }
  static int max_err_test_fails(void* m, int k) { return CVodeSetMaxErrTestFails(m, k); }
  static void free(void** m) { CVodeFree(m); }
  static char* flag_name(int flag) { return CVodeGetReturnFlagName(flag); }
  static constexpr int kRoot = CV_ROOT_RETURN, kTstop = CV_TSTOP_RETURN, kTooMuchWork = CV_TOO_MUCH_WORK,
                       kTooMuchAcc = CV_TOO_MUCH_ACC, kErrFailure = CV_ERR_FAILURE, kConvFailure = CV_CONV_FAILURE;
};
struct ArkApi {
  static int evolve(void* m, double tout, N_Vector y, double* t) { return ARKStepEvolve(m, tout, y, t, ARK_ONE_STEP); }
  static int dky(void* m, double t, N_Vector y) { return ARKStepGetDky(m, t, 0, y); }
  static int root_info(void* m, int* dirs) { return ARKStepGetRootInfo(m, dirs); }
  static int current_time(void* m, double* t) { return ARKStepGetCurrentTime(m, t); }
  static int last_step(void* m, double* h) { return ARKStepGetLastStep(m, h); }
  static int current_step(void* m, double* h) { return ARKStepGetCurrentStep(m, h); }
  static int err_weights(void* m, N_Vector w) { return ARKStepGetErrWeights(m, w); }
  static int init_step(void* m, double h) { return ARKStepSetInitStep(m, h); }
  static int stop_time(void* m, double t) { return ARKStepSetStopTime(m, t); }
  static int max_nonlin_iters(void* m, int k) { return ARKStepSetMaxNonlinIters(m, k); }
  static int nonlin_conv_coef(void* m, double c) { return ARKStepSetNonlinConvCoef(m, c); }
  static int max_err_test_fails(void* m, int k) { return ARKStepSetMaxErrTestFails(m, k); }
  static void free(void** m) { ARKStepFree(m); }
  static char* flag_name(int flag) { return ARKStepGetReturnFlagName(flag); }
  static constexpr int kRoot = ARK_ROOT_RETURN, kTstop = ARK_TSTOP_RETURN, kTooMuchWork = ARK_TOO_MUCH_WORK,
                       kTooMuchAcc = ARK_TOO_MUCH_ACC, kErrFailure = ARK_ERR_FAILURE, kConvFailure = ARK_CONV_FAILURE;
};

// The ARKODE table for a method: the name given (with or without "ARKODE_"), or the
// default (an L-stable, stiffly accurate ESDIRK of order 4; Dormand-Prince 5(4)).
std::string arkode_table(const SolverSettings& s) {
  std::string t = s.table.empty() ? (s.method == "dirk" ? "ESDIRK436L2SA_6_3_4" : "DORMAND_PRINCE_7_4_5") : s.table;
  return t.rfind("ARKODE_", 0) == 0 ? t : "ARKODE_" + t;
}

template <class Api>
class SundialsIntegrator final : public Integrator {
  static constexpr bool kArk = std::is_same_v<Api, ArkApi>;

 public:
  SundialsIntegrator(const SolverSettings& s, OdeSystem& sys) : s_(s), sys_(sys) {
    n_ = sys.size();
    implicit_ = s.method == "bdf" || s.method == "dirk";
    if (implicit_ && n_ > 0) {
      // The Newton matrix: assembled from the blocks (dense or KLU), or CVODE's differences.
      if (s.jacobian == "analytic" && sys.has_jacobian()) pattern_ = &sys.jacobian_pattern();
      sparse_ = pattern_ &&
                (s.linear_solver == "klu" || (s.linear_solver == "auto" && n_ >= SolverSettings::kAutoSparseStates &&
                                              pattern_->density() <= SolverSettings::kAutoSparseDensity));
      if (!sparse_ && n_ > kMaxDenseStates)
        throw SimulationError("the diagram has " + std::to_string(n_) +
                              " states; BDF's dense Newton matrix would need " + fmt_number(8.0 * n_ * n_ / 1e9) +
                              " GB and a dense factorisation per Jacobian. Try "
                              "--linear-solver klu (sparse; with the analytic Jacobian), --solver adams (no matrix), "
                              "rk4 or euler; dense BDF is for up to " +
                              std::to_string(kMaxDenseStates) + " states");
      if (pattern_) values_.assign(static_cast<std::size_t>(pattern_->nnz()), 0.0);
    }
    nroots_ = sys.num_roots();
    dirs_.assign(static_cast<std::size_t>(nroots_), 0);
    check_flag(SUNContext_Create(nullptr, &ctx_), "SUNContext_Create");
    // A diagram without states still gets a one-element vector (CVODE needs N >= 1);
    // its derivative is zero.
    y_ = check_ptr(N_VNew_Serial(std::max<sunindextype>(n_, 1), ctx_), "N_VNew_Serial");
    N_VConst(0.0, y_);
#if BLOCKSIM_SUNDIALS_UNOPTIMISED
    // Operations of our own where Debian's unoptimised build costs most (serial_vector_ops.hpp);
    // the package's vectors are cloned from y_ and inherit them.
    use_own_serial_ops(y_);
#endif
    if constexpr (!kArk) mem_ = check_ptr(CVodeCreate(s.method == "adams" ? CV_ADAMS : CV_BDF, ctx_), "CVodeCreate");
  }

  ~SundialsIntegrator() override {
    if (mem_) Api::free(&mem_);
    if (nls_) SUNNonlinSolFree(nls_);
    if (timed_ls_) SUNLinSolFreeEmpty(timed_ls_);
    if (ls_) SUNLinSolFree(ls_);
    if (A_) SUNMatDestroy(A_);
    if (noter_) N_VFreeEmpty(noter_);  // its content is this integrator
    if (ewt_) N_VDestroy(ewt_);
    if (y_) N_VDestroy(y_);
    if (ctx_) SUNContext_Free(&ctx_);
  }

  void start(double t0, const Eigen::Ref<const Eigen::VectorXd>& x0, double t_stop) override {
    Eigen::Map<Eigen::VectorXd>(data_of(y_), n_) = x0;
    if (!initialised_) {
      if constexpr (kArk)
        init_arkode(t0);
      else
        init_cvode(t0);
      initialised_ = true;
    } else {
      accumulate();
      ++restarts_;
      if constexpr (kArk) {
        const bool dirk = s_.method == "dirk";
        check_flag(ARKStepReInit(mem_, dirk ? nullptr : &SundialsIntegrator::rhs_callback,
                                 dirk ? &SundialsIntegrator::rhs_callback : nullptr, t0, y_),
                   "ARKStepReInit");
      } else {
        check_flag(CVodeReInit(mem_, t0, y_), "CVodeReInit");
      }
    }
    if (s_.initial_step > 0) check_flag(Api::init_step(mem_, s_.initial_step), "SetInitStep");
    check_flag(Api::stop_time(mem_, t_stop), "SetStopTime");
    t_ = t0;
    tn_ = t0;
    t_stop_ = t_stop;
    root_pending_ = false;
  }

  void extend(double t_stop) override {
    check_flag(Api::stop_time(mem_, t_stop), "SetStopTime");
    t_stop_ = t_stop;
  }

  // The package is driven one internal step at a time (CV_ONE_STEP, ARK_ONE_STEP); output
  // times inside a step are interpolated (GetDky), so many outputs per step cost no extra
  // root-function evaluations (the normal mode evaluates the zero crossings at every
  // output time).
  AdvanceResult advance(double tout, Eigen::Ref<Eigen::VectorXd> x) override {
    const AdvanceResult res = step_past(tout, x);
    if (res.root) return res;
    if (tout > t_) {
      check_flag(Api::dky(mem_, tout, y_), "GetDky");
      t_ = tout;
    }
    x = Eigen::Map<const Eigen::VectorXd>(data_of(y_), n_);
    return res;
  }

  AdvanceResult step_past(double tout, Eigen::Ref<Eigen::VectorXd> x) override {
    AdvanceResult res;
    res.t = tout;
    if (tout > t_) {
      error_text_.clear();
      fault_.clear();
      // max_steps bounds the internal steps of the whole run (every segment), whatever the
      // output interval: CVODE's own mxstep counts per output time in CV_NORMAL mode.
      while (!(tout <= tn_) && !(root_pending_ && root_t_ <= tout)) {
        double t_reached = tn_;
        int flag = run_steps_ >= s_.max_steps ? Api::kTooMuchWork : Api::evolve(mem_, t_stop_, y_, &t_reached);
        if (flag != Api::kTooMuchWork) ++run_steps_;
        if (flag == Api::kTooMuchWork && error_text_.empty())
          error_text_ = "the run took max_steps = " + std::to_string(s_.max_steps) +
                        " internal steps by t = " + fmt_number(tn_) + " (the limit counts the steps of the whole run)";
        if (flag < 0) {
          double tcur = t_, hlast = 0.0;
          Api::current_time(mem_, &tcur);
          Api::last_step(mem_, &hlast);
          t_ = tcur;
          throw SimulationError(failure_message(flag, tcur, hlast));
        }
        if (flag == Api::kRoot) {
          // y_ holds the solution at the root; the step went on to the current time.
          check_flag(Api::root_info(mem_, dirs_.data()), "GetRootInfo");
          root_pending_ = true;
          root_t_ = t_reached;
          root_y_ = Eigen::Map<const Eigen::VectorXd>(data_of(y_), n_);
          Api::current_time(mem_, &tn_);
        } else {
          tn_ = flag == Api::kTstop ? t_stop_ : t_reached;
          sys_.step_accepted(tn_, data_of(y_));
        }
      }
      if (root_pending_ && root_t_ <= tout) {
        root_pending_ = false;
        res.root = true;
        res.t = root_t_;
        t_ = root_t_;
        x = root_y_;
      }
    }
    return res;
  }

  // CVODE's polynomial (ARKODE's dense output is of another kind: its steps interpolate
  // with GetDky). A diagram without states has nothing to interpolate.
  bool has_nordsieck() const override { return !kArk && n_ > 0; }

  // After a step, CVODE's tn, h (the step just taken: the next one is rescaled when it
  // starts) and q (the order it was taken with) are CVodeGetCurrentTime, CVodeGetLastStep
  // and CVodeGetLastOrder, what CVodeGetDky reads. Where the vectors zn[0..q] are is not
  // in CVODE's interface; they are the vectors CVodeGetDky combines, and a vector of ours
  // whose linear combination only notes them is handed to it once per new order (CVODE
  // makes the array once, in CVodeInit: the addresses stay).
  const NordsieckStep& nordsieck() override {
    if (!has_nordsieck()) return Integrator::nordsieck();
    if constexpr (!kArk) {
      if (dense_.serial != run_steps_) {
        int q = 0;
        check_flag(CVodeGetCurrentTime(mem_, &dense_.tn), "CVodeGetCurrentTime");
        check_flag(CVodeGetLastStep(mem_, &dense_.h), "CVodeGetLastStep");
        check_flag(CVodeGetLastOrder(mem_, &q), "CVodeGetLastOrder");
        if (q < 1 || q + 1 > NordsieckStep::kMaxVectors)
          throw SimulationError("CVODE: order " + std::to_string(q) + " out of range");
        if (q > noted_q_) {
          if (!noter_) {
            noter_ = check_ptr(N_VNewEmpty(ctx_), "N_VNewEmpty");
            check_flag(N_VCopyOps(y_, noter_), "N_VCopyOps");
            noter_->ops->nvlinearcombination = &SundialsIntegrator::note_vectors;
            noter_->content = this;
          }
          noted_ = 0;
          check_flag(CVodeGetDky(mem_, dense_.tn, 0, noter_), "GetDky");
          if (noted_ != q + 1)
            throw SimulationError("CVODE: the dense output combined " + std::to_string(noted_) + " vectors at order " +
                                  std::to_string(q));
          noted_q_ = q;
        }
        dense_.q = q;
        dense_.n = n_;
        dense_.serial = run_steps_;
      }
    }
    return dense_;
  }
  const std::vector<int>& root_directions() const override { return dirs_; }

 private:
  // GetReturnFlagName returns a string the caller must free.
  static std::string flag_name(int flag) {
    char* name = Api::flag_name(flag);
    std::string s = name ? name : "unknown flag " + std::to_string(flag);
    std::free(name);
    return s;
  }
  static void check_flag(int flag, const char* call) {
    if (flag < 0)
      throw SimulationError(std::string(kArk ? "ARKODE: " : "CVODE: ") + call + " failed with " + flag_name(flag));
  }
  // Tolerances as the package wants them (it keeps a copy of a vector).
  template <class Scalar, class Vector>
  void tolerances(Scalar scalar, Vector vector) {
    if (s_.atol_per_state.empty() || n_ == 0) {
      check_flag(scalar(mem_, s_.rtol, s_.atol), "SStolerances");
    } else {
      N_Vector tol = check_ptr(N_VNew_Serial(n_, ctx_), "N_VNew_Serial");
      std::copy(s_.atol_per_state.begin(), s_.atol_per_state.end(), data_of(tol));
      const int flag = vector(mem_, s_.rtol, tol);
      N_VDestroy(tol);
      check_flag(flag, "SVtolerances");
    }
  }
  // The Newton matrix of an implicit method: dense or KLU, with the assembled Jacobian.
  void make_linear_solver() {
    const sunindextype n = std::max<sunindextype>(n_, 1);
    if (sparse_) {
      A_ = check_ptr(SUNSparseMatrix(n, n, static_cast<sunindextype>(pattern_->nnz()), CSC_MAT, ctx_),
                     "SUNSparseMatrix");
      ls_ = check_ptr(SUNLinSol_KLU(y_, A_, ctx_), "SUNLinSol_KLU");
    } else {
      A_ = check_ptr(SUNDenseMatrix(n, n, ctx_), "SUNDenseMatrix");
      ls_ = check_ptr(SUNLinSol_Dense(y_, A_, ctx_), "SUNLinSol_Dense");
    }
    if (pattern_) {
      ewt_ = check_ptr(N_VNew_Serial(n, ctx_), "N_VNew_Serial");
      scale_.assign(static_cast<std::size_t>(n_), 1.0);
    }
    if (s_.profile) {
      // A linear solver of our own in front of the real one, timing its setup (the
      // factorisation) and solve; SUNDIALS' documented way to supply a linear solver.
      timed_ls_ = check_ptr(SUNLinSolNewEmpty(ctx_), "SUNLinSolNewEmpty");
      timed_ls_->content = this;
      timed_ls_->ops->gettype = [](SUNLinearSolver S) { return SUNLinSolGetType(self_of(S)->ls_); };
      timed_ls_->ops->getid = [](SUNLinearSolver S) { return SUNLinSolGetID(self_of(S)->ls_); };
      timed_ls_->ops->initialize = [](SUNLinearSolver S) { return SUNLinSolInitialize(self_of(S)->ls_); };
      timed_ls_->ops->setup = [](SUNLinearSolver S, SUNMatrix A) {
        const ScopedTimer timer(&self_of(S)->time_setup_);
        return SUNLinSolSetup(self_of(S)->ls_, A);
      };
      timed_ls_->ops->solve = [](SUNLinearSolver S, SUNMatrix A, N_Vector x, N_Vector b, sunrealtype tol) {
        const ScopedTimer timer(&self_of(S)->time_solve_);
        return SUNLinSolSolve(self_of(S)->ls_, A, x, b, tol);
      };
      timed_ls_->ops->lastflag = [](SUNLinearSolver S) { return SUNLinSolLastFlag(self_of(S)->ls_); };
      timed_ls_->ops->free = [](SUNLinearSolver) { return 0; };  // the destructor frees both
    }
  }
  SUNLinearSolver linear_solver() const { return timed_ls_ ? timed_ls_ : ls_; }
  static SundialsIntegrator* self_of(SUNLinearSolver S) { return static_cast<SundialsIntegrator*>(S->content); }
  // Where a profiled part's time goes: null (no clock read) unless s_.profile.
  double* profiled(double& total) { return s_.profile ? &total : nullptr; }

  void init_cvode(double t0) {
    check_flag(CVodeInit(mem_, &SundialsIntegrator::rhs_callback, t0, y_), "CVodeInit");
    check_flag(CVodeSetUserData(mem_, this), "CVodeSetUserData");
    check_flag(CVodeSetErrHandlerFn(mem_, &SundialsIntegrator::error_callback, this), "CVodeSetErrHandlerFn");
    tolerances(CVodeSStolerances, CVodeSVtolerances);
    if (s_.method == "adams") {
      nls_ = check_ptr(SUNNonlinSol_FixedPoint(y_, 0, ctx_), "SUNNonlinSol_FixedPoint");
      check_flag(CVodeSetNonlinearSolver(mem_, nls_), "CVodeSetNonlinearSolver");
    } else {
      make_linear_solver();
      check_flag(CVodeSetLinearSolver(mem_, linear_solver(), A_), "CVodeSetLinearSolver");
      if (pattern_) check_flag(CVodeSetJacFn(mem_, &SundialsIntegrator::jac_callback), "CVodeSetJacFn");
    }
    check_flag(CVodeSetMaxNumSteps(mem_, s_.max_steps), "CVodeSetMaxNumSteps");
    if (s_.max_step > 0) check_flag(CVodeSetMaxStep(mem_, s_.max_step), "CVodeSetMaxStep");
    if (s_.max_order > 0) check_flag(CVodeSetMaxOrd(mem_, s_.max_order), "CVodeSetMaxOrd");
    if (s_.stability_limit_detection) check_flag(CVodeSetStabLimDet(mem_, SUNTRUE), "CVodeSetStabLimDet");
    set_common_tuning();
    check_flag(CVodeSetMaxHnilWarns(mem_, -1), "CVodeSetMaxHnilWarns");
    if (nroots_ > 0) {
      check_flag(CVodeRootInit(mem_, nroots_, &SundialsIntegrator::root_callback), "CVodeRootInit");
      // An event never disables a function: warn-free restarts at a root.
      check_flag(CVodeSetNoInactiveRootWarn(mem_), "CVodeSetNoInactiveRootWarn");
    }
  }

  // The tuning both packages take (0: their default).
  void set_common_tuning() {
    if (s_.max_nonlinear_iters > 0)
      check_flag(Api::max_nonlin_iters(mem_, s_.max_nonlinear_iters), "SetMaxNonlinIters");
    if (s_.nonlinear_conv_coef > 0)
      check_flag(Api::nonlin_conv_coef(mem_, s_.nonlinear_conv_coef), "SetNonlinConvCoef");
    if (s_.max_error_test_fails > 0)
      check_flag(Api::max_err_test_fails(mem_, s_.max_error_test_fails), "SetMaxErrTestFails");
  }

  // ARKStep: the method's right-hand side implicit (DIRK) or explicit (ERK).
  void init_arkode(double t0) {
    const bool dirk = s_.method == "dirk";
    mem_ = check_ptr(ARKStepCreate(dirk ? nullptr : &SundialsIntegrator::rhs_callback,
                                   dirk ? &SundialsIntegrator::rhs_callback : nullptr, t0, y_, ctx_),
                     "ARKStepCreate");
    check_flag(ARKStepSetUserData(mem_, this), "ARKStepSetUserData");
    check_flag(ARKStepSetErrHandlerFn(mem_, &SundialsIntegrator::error_callback, this), "ARKStepSetErrHandlerFn");
    tolerances(ARKStepSStolerances, ARKStepSVtolerances);
    const std::string table = arkode_table(s_);
    check_flag(
        ARKStepSetTableName(mem_, dirk ? table.c_str() : "ARKODE_DIRK_NONE", dirk ? "ARKODE_ERK_NONE" : table.c_str()),
        "ARKStepSetTableName");
    if (dirk) {
      make_linear_solver();
      check_flag(ARKStepSetLinearSolver(mem_, linear_solver(), A_), "ARKStepSetLinearSolver");
      if (pattern_) check_flag(ARKStepSetJacFn(mem_, &SundialsIntegrator::jac_callback), "ARKStepSetJacFn");
    }
    check_flag(ARKStepSetMaxNumSteps(mem_, s_.max_steps), "ARKStepSetMaxNumSteps");
    if (s_.max_step > 0) check_flag(ARKStepSetMaxStep(mem_, s_.max_step), "ARKStepSetMaxStep");
    set_common_tuning();
    if (s_.predictor > 0) check_flag(ARKStepSetPredictorMethod(mem_, s_.predictor), "ARKStepSetPredictorMethod");
    check_flag(ARKStepSetMaxHnilWarns(mem_, -1), "ARKStepSetMaxHnilWarns");
    if (nroots_ > 0) {
      check_flag(ARKStepRootInit(mem_, nroots_, &SundialsIntegrator::root_callback), "ARKStepRootInit");
      check_flag(ARKStepSetNoInactiveRootWarn(mem_), "ARKStepSetNoInactiveRootWarn");
    }
  }

 public:
  double current_time() const override { return t_; }

  SolverStats stats() const override {
    SolverStats s = acc_;
    add_current(s);
    s.restarts = restarts_;
    if (implicit_) {
      s.jacobian = pattern_ ? "analytic" : "dq";
      s.linear_solver = sparse_ ? "klu" : "dense";
      s.jacobian_nnz = pattern_ ? pattern_->nnz() : 0;
    }
    if (s_.profile) {
      s.time_rhs_s = time_rhs_;
      s.time_jacobian_s = time_jac_;
      s.time_linear_setup_s = time_setup_;
      s.time_linear_solve_s = time_solve_;
      s.time_roots_s = time_roots_;
    }
    return s;
  }

 private:
  // The linear combination of noter_: CVodeGetDky passes zn[q], ..., zn[0].
  static int note_vectors(int nvec, sunrealtype*, N_Vector* X, N_Vector z) {
    auto* self = static_cast<SundialsIntegrator*>(z->content);
    self->noted_ = nvec;
    for (int i = 0; i < nvec && i < NordsieckStep::kMaxVectors; ++i) self->dense_.zn[nvec - 1 - i] = data_of(X[i]);
    return 0;
  }
  static int rhs_callback(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<SundialsIntegrator*>(user);
    double* yd = data_of(ydot);
    if (self->n_ == 0) {
      yd[0] = 0.0;
      return 0;
    }
    try {  // never let an exception cross CVODE's C frames
      const ScopedTimer timer(self->profiled(self->time_rhs_));
      const int r = self->sys_.rhs(t, data_of(y), yd);
      if (r != 0) self->fault_ = self->sys_.last_fault();
      return r;
    } catch (const std::exception& e) {
      self->fault_ = e.what();
      return -1;
    } catch (...) {
      self->fault_ = "unknown exception in the right-hand side";
      return -1;
    }
  }

  // J = df/dx assembled by the system, into CVODE's dense or CSC matrix.
  static int jac_callback(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix J, void* user, N_Vector, N_Vector,
                          N_Vector) {
    auto* self = static_cast<SundialsIntegrator*>(user);
    const ScopedTimer timer(self->profiled(self->time_jac_));
    try {
      // Blocks without partial derivatives are differenced with CVODE's own increments
      // (cvLsDenseDQJac): max(sqrt(eps) |x_j|, minInc / ewt_j), minInc = 1000 |h| eps N
      // ||f||_wrms. As a typical magnitude: scale_j = minInc / (sqrt(eps) ewt_j).
      if (Api::err_weights(self->mem_, self->ewt_) == 0) {
        double h = 0.0;
        Api::current_step(self->mem_, &h);
        const double eps = std::numeric_limits<double>::epsilon(), srur = std::sqrt(eps);
        const double fnorm = N_VWrmsNorm(fy, self->ewt_);
        const double min_inc = fnorm != 0.0 ? 1000.0 * std::abs(h) * eps * self->n_ * fnorm : 1.0;
        const double* w = data_of(self->ewt_);
        for (int i = 0; i < self->n_; ++i)
          self->scale_[static_cast<std::size_t>(i)] = w[i] > 0 ? min_inc / (srur * w[i]) : 1.0;
      }
      const int r = self->sys_.jacobian(t, data_of(y), self->scale_.data(), self->values_.data());
      if (r != 0) {
        self->fault_ = self->sys_.last_fault();
        return r;
      }
      const SparsePattern& p = *self->pattern_;
      if (self->sparse_) {
        // SUNMatZero clears the index arrays too: write the pattern every time.
        sunindextype* colptr = SUNSparseMatrix_IndexPointers(J);
        sunindextype* rowidx = SUNSparseMatrix_IndexValues(J);
        std::copy(p.colptr.begin(), p.colptr.end(), colptr);
        std::copy(p.rowidx.begin(), p.rowidx.end(), rowidx);
        std::copy(self->values_.begin(), self->values_.end(), SUNSparseMatrix_Data(J));
      } else {
        double* a = SUNDenseMatrix_Data(J);
        const auto ld =
            static_cast<std::size_t>(SUNDenseMatrix_LData(J)) / static_cast<std::size_t>(std::max(self->n_, 1));
        std::fill(a, a + SUNDenseMatrix_LData(J), 0.0);
        for (int c = 0; c < p.n; ++c)
          for (int k = p.colptr[static_cast<std::size_t>(c)]; k < p.colptr[static_cast<std::size_t>(c) + 1]; ++k)
            a[static_cast<std::size_t>(c) * ld + static_cast<std::size_t>(p.rowidx[static_cast<std::size_t>(k)])] =
                self->values_[static_cast<std::size_t>(k)];
      }
      return 0;
    } catch (const std::exception& e) {
      self->fault_ = e.what();
      return -1;
    } catch (...) {
      self->fault_ = "unknown exception in the Jacobian";
      return -1;
    }
  }

  static int root_callback(sunrealtype t, N_Vector y, sunrealtype* g, void* user) {
    auto* self = static_cast<SundialsIntegrator*>(user);
    try {
      const ScopedTimer timer(self->profiled(self->time_roots_));
      return self->sys_.roots(t, data_of(y), g) == 0 ? 0 : -1;
    } catch (const std::exception& e) {
      self->fault_ = e.what();
      return -1;
    } catch (...) {
      return -1;
    }
  }

  static void error_callback(int, const char*, const char*, char* msg, void* user) {
    static_cast<SundialsIntegrator*>(user)->error_text_ = msg;
  }

  std::string method_label() const {
    if constexpr (kArk)
      return std::string("ARKODE ") + (s_.method == "dirk" ? "DIRK " : "ERK ") + arkode_table(s_).substr(7);
    else
      return s_.method == "adams" ? "CVODE Adams" : "CVODE BDF";
  }

  std::string failure_message(int flag, double t, double h) const {
    std::string m = method_label() + " failed at t = " + fmt_number(t) + " (last step size " + fmt_number(h) +
                    "): " + flag_name(flag);
    if (!error_text_.empty()) m += ": " + error_text_;
    if (!fault_.empty()) m += "; the right-hand side failed on the way: " + fault_;
    const bool explicit_method = s_.method == "adams" || s_.method == "erk";
    if (flag == Api::kTooMuchWork)
      m += explicit_method ? ". Try: the bdf solver (or dirk) if the diagram is stiff (`blocksim stiffness` says), "
                             "looser tolerances, "
                             "or a larger max_steps (--max-steps)"
                           : ". Try: a larger max_steps (--max-steps) or looser tolerances; many steps with an "
                             "implicit method point "
                             "at a fast oscillation, a chattering switch (see the events count) or a blow-up";
    else if (flag == Api::kTooMuchAcc)
      m += ". Try: looser tolerances (--rtol, --atol)";
    else if (flag == Api::kErrFailure || flag == Api::kConvFailure)
      m += std::string(". Try: a max step (--max-step), tighter or looser tolerances, ") +
           (s_.method == "dirk" ? "more Newton iterations and a tighter nonlinear test (max_nonlinear_iters=8, "
                                  "nonlinear_conv_coef=1e-7 as SUNDIALS' ark_robertson example), "
                                : "") +
           "or the bdf solver; check the diagram for an unhandled discontinuity or a blow-up";
    return m;
  }

  void add_current(SolverStats& s) const {
    if (!initialised_) return;
    long v = 0, w = 0;
    double h = 0.0;
    if constexpr (kArk) {
      if (ARKStepGetNumSteps(mem_, &v) == ARK_SUCCESS) s.steps += v;
      if (ARKStepGetNumRhsEvals(mem_, &v, &w) == ARK_SUCCESS) s.rhs_evals += v + w;
      if (ARKStepGetNumErrTestFails(mem_, &v) == ARK_SUCCESS) s.err_test_fails += v;
      if (ls_) {
        if (ARKStepGetNumNonlinSolvIters(mem_, &v) == ARK_SUCCESS) s.newton_iters += v;
        if (ARKStepGetNumNonlinSolvConvFails(mem_, &v) == ARK_SUCCESS) s.nonlin_conv_fails += v;
        if (ARKStepGetNumJacEvals(mem_, &v) == ARK_SUCCESS) s.jac_evals += v;
        if (ARKStepGetNumLinRhsEvals(mem_, &v) == ARK_SUCCESS) s.rhs_evals_jac += v;
        if (ARKStepGetNumLinSolvSetups(mem_, &v) == ARK_SUCCESS) s.linear_setups += v;
      }
      if (ARKStepGetLastStep(mem_, &h) == ARK_SUCCESS && h != 0.0) s.last_step = h;
    } else {
      if (CVodeGetNumSteps(mem_, &v) == CV_SUCCESS) s.steps += v;
      if (CVodeGetNumRhsEvals(mem_, &v) == CV_SUCCESS) s.rhs_evals += v;
      if (CVodeGetNumNonlinSolvIters(mem_, &v) == CV_SUCCESS) s.newton_iters += v;
      if (CVodeGetNumNonlinSolvConvFails(mem_, &v) == CV_SUCCESS) s.nonlin_conv_fails += v;
      if (CVodeGetNumErrTestFails(mem_, &v) == CV_SUCCESS) s.err_test_fails += v;
      if (ls_) {
        if (CVodeGetNumJacEvals(mem_, &v) == CV_SUCCESS) s.jac_evals += v;
        if (CVodeGetNumLinRhsEvals(mem_, &v) == CV_SUCCESS) s.rhs_evals_jac += v;
        if (CVodeGetNumLinSolvSetups(mem_, &v) == CV_SUCCESS) s.linear_setups += v;
      }
      if (CVodeGetLastStep(mem_, &h) == CV_SUCCESS && h != 0.0) s.last_step = h;
    }
  }
  void accumulate() {
    SolverStats s = acc_;
    add_current(s);
    acc_ = s;
  }

  SolverSettings s_;
  OdeSystem& sys_;
  SUNLinearSolver timed_ls_ = nullptr;  // the profiling front of ls_ (s_.profile)
  double time_rhs_ = 0.0, time_jac_ = 0.0, time_setup_ = 0.0, time_solve_ = 0.0, time_roots_ = 0.0;
  int n_ = 0, nroots_ = 0;
  std::vector<int> dirs_;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  SUNMatrix A_ = nullptr;
  const SparsePattern* pattern_ = nullptr;  // the assembled Jacobian's (null: CVODE differences)
  bool sparse_ = false, implicit_ = false;
  std::vector<double> values_, scale_;
  N_Vector ewt_ = nullptr;
  SUNLinearSolver ls_ = nullptr;
  SUNNonlinearSolver nls_ = nullptr;
  void* mem_ = nullptr;
  bool initialised_ = false;
  double t_ = 0.0;             // the time of the last solution returned
  double tn_ = 0.0;            // how far CVODE has stepped (interpolation is valid back to its last step)
  double t_stop_ = 0.0;        // the segment end
  bool root_pending_ = false;  // a zero crossing found beyond the last output time
  double root_t_ = 0.0;
  Eigen::VectorXd root_y_;
  long restarts_ = 0;
  long run_steps_ = 0;           // internal steps taken in this run, every segment
  NordsieckStep dense_;          // the last step's polynomial, when asked for (nordsieck())
  N_Vector noter_ = nullptr;     // notes where zn is (nordsieck()); holds no values
  int noted_q_ = 0, noted_ = 0;  // the highest order whose vectors are noted; vectors noted
  SolverStats acc_;
  std::string error_text_, fault_;
};

}  // namespace

std::unique_ptr<Integrator> make_cvode_integrator(const SolverSettings& s, OdeSystem& sys) {
  return std::make_unique<SundialsIntegrator<CvodeApi>>(s, sys);
}

std::unique_ptr<Integrator> make_arkode_integrator(const SolverSettings& s, OdeSystem& sys) {
  return std::make_unique<SundialsIntegrator<ArkApi>>(s, sys);
}

}  // namespace blocksim
