// Integrators: one interface over CVODE (BDF, Adams), ARKODE (DIRK/ESDIRK and ERK tables)
// and the fixed-step methods (classical RK4, explicit Euler). The simulator drives an
// integrator segment by segment (between time breakpoints); nothing outside
// sundials_integrator.cpp sees SUNDIALS.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "framework/solve/dense_output.hpp"
#include "framework/solve/settings.hpp"

namespace blocksim {

// The structure of a Jacobian in compressed sparse column form. Row indices are sorted
// within each column and every diagonal entry is present.
struct SparsePattern {
  int n = 0;
  std::vector<int> colptr;  // n + 1 entries
  std::vector<int> rowidx;  // nnz entries
  long nnz() const { return static_cast<long>(rowidx.size()); }
  double density() const { return n > 0 ? static_cast<double>(nnz()) / (static_cast<double>(n) * n) : 0.0; }
};

// The ODE x' = f(t, x) an integrator solves.
class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  virtual int size() const = 0;
  // Returns 0 on success, > 0 for a recoverable failure (a non-finite value: the solver
  // may retry with a smaller step), < 0 for an unrecoverable one.
  virtual int rhs(double t, const double* x, double* xdot) = 0;
  // Why the last call failed (block, port, time).
  virtual const std::string& last_fault() const = 0;
  // "block \"plant\" state 2": for messages about state element i.
  virtual std::string describe_state(int i) const { return "state " + std::to_string(i); }
  // Zero-crossing functions g(t, x); an event is a sign change of one element.
  virtual int num_roots() const { return 0; }
  virtual int roots(double, const double*, double*) { return 0; }
  // The Jacobian df/dx, when the system can assemble it: its pattern (fixed), then its
  // values at (t, x) in the pattern's order. `state_scale` (or null): a typical magnitude
  // of each state (the integrator's 1 / error weight), for difference quotients. Returns
  // like rhs().
  virtual bool has_jacobian() const { return false; }
  virtual const SparsePattern& jacobian_pattern() { throw std::logic_error("no Jacobian"); }
  virtual int jacobian(double, const double*, const double*, double*) { return -1; }
  // Called by the integrator after every step it accepts (not one that ended at a zero
  // crossing: the run restarts there), with the solution at the step's end.
  virtual void step_accepted(double t, const double* x) { (void)t, (void)x; }
};

// How an advance ended.
struct AdvanceResult {
  bool root = false;  // stopped at a zero crossing at time t (else reached tout)
  double t = 0.0;
};

struct SolverStats {
  long steps = 0;
  long rhs_evals = 0;      // calls of the right-hand side by the method itself
  long rhs_evals_jac = 0;  // calls made to build difference-quotient Jacobians
  long jac_evals = 0;
  long newton_iters = 0;
  long nonlin_conv_fails = 0;
  long err_test_fails = 0;
  long restarts = 0;  // re-initialisations at breakpoints
  double last_step = 0.0;
  std::string jacobian, linear_solver;  // what BDF used: "analytic"/"dq", "dense"/"klu"
  long jacobian_nnz = 0;                // entries of the assembled Jacobian's pattern
  long jacobian_block_evals = 0;        // block calls differencing blocks without derivatives
  long linear_setups = 0;               // Newton matrices formed and factorised
  // With SolverSettings::profile: seconds in the right-hand side (every call, the
  // difference-quotient Jacobians' included), in the assembled Jacobian, and in the linear
  // solver's setup (factorisation) and solves, and in the zero-crossing functions.
  // Negative: not measured.
  double time_rhs_s = -1, time_jacobian_s = -1, time_linear_setup_s = -1, time_linear_solve_s = -1, time_roots_s = -1;
  nlohmann::json to_json() const;
};

class Integrator {
 public:
  virtual ~Integrator() = default;
  // Starts (or restarts, after a discontinuity) at (t0, x0). The integrator never steps
  // past t_stop.
  virtual void start(double t0, const Eigen::Ref<const Eigen::VectorXd>& x0, double t_stop) = 0;
  // Goes on past the current t_stop to a later one without a restart: nothing changed at
  // the old one (a sample hit that left the states and the continuous part's modes as
  // they were).
  virtual void extend(double t_stop) = 0;
  // Advances to tout (<= t_stop) and writes x(tout) -- or stops early at a zero crossing
  // and writes x there (result.root, result.t; then root_directions() tells which).
  // Throws SimulationError on failure, after which current_time() tells how far it got.
  virtual AdvanceResult advance(double tout, Eigen::Ref<Eigen::VectorXd> x) = 0;
  // Integrators whose steps leave a polynomial (CVODE's Nordsieck array, dense_output.hpp)
  // can have rows interpolated elsewhere. step_past(tout, x) steps as advance() does until
  // tout lies in the last step, or stops at a zero crossing first (and then writes x there,
  // as advance() does), but does not interpolate at tout: nordsieck() describes the step
  // (valid until the next call that steps), and advance(tout, x) would only interpolate.
  virtual bool has_nordsieck() const { return false; }
  virtual AdvanceResult step_past(double tout, Eigen::Ref<Eigen::VectorXd> x) {
    (void)tout, (void)x;
    throw std::logic_error("step_past: this integrator has no polynomial");
  }
  virtual const NordsieckStep& nordsieck() { throw std::logic_error("nordsieck: this integrator has no polynomial"); }
  // After a root: +1 / -1 for each zero-crossing function that rose / fell, else 0.
  virtual const std::vector<int>& root_directions() const = 0;
  virtual double current_time() const = 0;
  virtual SolverStats stats() const = 0;
};

std::unique_ptr<Integrator> make_integrator(const SolverSettings& s, OdeSystem& sys);

std::unique_ptr<Integrator> make_cvode_integrator(const SolverSettings& s, OdeSystem& sys);
std::unique_ptr<Integrator> make_arkode_integrator(const SolverSettings& s, OdeSystem& sys);
std::unique_ptr<Integrator> make_fixed_step_integrator(const SolverSettings& s, OdeSystem& sys);

}  // namespace blocksim
