// Fixed-step explicit methods: classical fourth-order Runge-Kutta and explicit Euler.
//
// Steps lie on one uniform grid origin + k dt for the whole run (the run's start, or the
// grid of the run a continued run continues): a segment that starts between grid points
// (after an event) takes a short step to the next one, and the last step before a
// breakpoint is shortened to land on it. Grid times are computed as origin + k dt, never
// accumulated, so two runs that pass the same grid point step identically from it on: a
// run continued from a saved state at a grid point equals the one-shot run bit for bit.
// Output times between grid points are interpolated -- cubic Hermite for RK4 (third order, using the slope at
// the step's end, which is the next step's first stage and so costs nothing extra), linear
// for Euler -- so the output interval never changes the steps and the stability of the
// method is exactly that of its step dt. Work vectors are sized once.
//
// Zero crossings: after each step the zero-crossing functions are compared with their
// values at the step's start; on a sign change the step is repeated with a bisected length
// until the crossing is bracketed to 1e-12 of the step, and the integrator stops there
// (on the far side of the crossing), like CVODE's rootfinding does.
#include <cmath>

#include "framework/core/diagnostics.hpp"
#include "framework/solve/integrator.hpp"
#include "framework/core/params.hpp"

namespace blocksim {
namespace {

class FixedStepIntegrator final : public Integrator {
 public:
  FixedStepIntegrator(const SolverSettings& s, OdeSystem& sys)
      : dt_(s.dt),
        origin_(s.grid_origin),
        run_end_(s.run_end),
        rk4_(s.method == "rk4"),
        resume_on_grid_(s.resume_on_grid),
        sys_(sys) {
    const int n = sys.size();
    for (Eigen::VectorXd* v : {&x_, &x_prev_, &f_prev_, &k1_, &k2_, &k3_, &k4_, &tmp_, &trial_}) v->setZero(n);
    nroots_ = sys.num_roots();
    g_prev_.setZero(nroots_);
    g_new_.setZero(nroots_);
    dirs_.assign(static_cast<std::size_t>(nroots_), 0);
  }

  void start(double t0, const Eigen::Ref<const Eigen::VectorXd>& x0, double t_stop) override {
    const bool first = !started_;
    if (started_) ++stats_.restarts;
    started_ = true;
    x_ = x0;
    if (std::isnan(origin_)) origin_ = t0;
    // The grid point at or just before t0; a start within rounding of a grid point is on it
    // and steps from its grid time -- at a restart only when that is not before t0 (the
    // right-hand side is not evaluated before a breakpoint it starts after).
    k_ = static_cast<long>(std::floor((t0 - origin_) / dt_ + 1e-9));
    const double on = grid(k_);
    const bool snap = std::abs(on - t0) <= 1e-9 * dt_ && (on >= t0 || (first && resume_on_grid_));
    t_prev_ = t_ = snap ? on : t0;
    t_stop_ = t_stop;
    k1_valid_ = false;
    root_pending_ = false;
    if (nroots_ > 0) eval_roots(t_, x_, g_prev_);
  }

  void extend(double t_stop) override { t_stop_ = t_stop; }

  AdvanceResult advance(double tout, Eigen::Ref<Eigen::VectorXd> x) override {
    if (tout > t_stop_) tout = t_stop_;
    const double eps = 1e-9 * dt_;
    // A crossing located past an earlier output time is reported once that time is out.
    while (!root_pending_ && t_ < tout - eps) root_pending_ = step();
    if (root_pending_ && t_ <= tout + eps) {
      root_pending_ = false;
      x = x_;
      return {true, t_};
    }
    if (std::abs(t_ - tout) <= eps) {
      x = x_;
      return {false, tout};
    }
    // tout lies inside the last step [t_prev_, t_].
    const double h = t_ - t_prev_;
    const double s = (tout - t_prev_) / h;
    if (!rk4_) {
      x = (1.0 - s) * x_prev_ + s * x_;
      return {false, tout};
    }
    ensure_k1();  // slope at the step's end
    const double h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s);
    const double h01 = s * s * (3 - 2 * s), h11 = s * s * (s - 1);
    x = h00 * x_prev_ + (h10 * h) * f_prev_ + h01 * x_ + (h11 * h) * k1_;
    return {false, tout};
  }

  const std::vector<int>& root_directions() const override { return dirs_; }

  double current_time() const override { return t_; }
  SolverStats stats() const override { return stats_; }

 private:
  void eval(double t, const Eigen::VectorXd& x, Eigen::VectorXd& k) {
    ++stats_.rhs_evals;
    const int r = sys_.rhs(t, x.data(), k.data());
    if (r != 0)
      throw SimulationError(std::string(rk4_ ? "RK4" : "Euler") + " failed at t = " + fmt_number(t) + " (step size " +
                            fmt_number(dt_) + "): " + sys_.last_fault() +
                            ". Try: a smaller dt (--dt), or an implicit solver (--solver bdf)");
  }
  void ensure_k1() {
    if (!k1_valid_) eval(t_, x_, k1_);
    k1_valid_ = true;
  }

  void eval_roots(double t, const Eigen::VectorXd& x, Eigen::VectorXd& g) {
    if (sys_.roots(t, x.data(), g.data()) != 0)
      throw SimulationError("zero-crossing evaluation failed at t = " + fmt_number(t) + ": " + sys_.last_fault());
  }
  // One step of size h from (t0, x0) whose slope f0 is known, into `out`.
  void single_step(double t0, const Eigen::VectorXd& x0, const Eigen::VectorXd& f0, double h, Eigen::VectorXd& out) {
    if (!rk4_) {
      out = x0 + h * f0;
      return;
    }
    tmp_ = x0 + (0.5 * h) * f0;
    eval(t0 + 0.5 * h, tmp_, k2_);
    tmp_ = x0 + (0.5 * h) * k2_;
    eval(t0 + 0.5 * h, tmp_, k3_);
    tmp_ = x0 + h * k3_;
    eval(t0 + h, tmp_, k4_);
    out = x0 + (h / 6.0) * (f0 + 2.0 * k2_ + 2.0 * k3_ + k4_);
  }
  static bool crossed(double a, double b) { return (a < 0 && b >= 0) || (a > 0 && b <= 0); }
  bool any_crossed(const Eigen::VectorXd& g) const {
    for (int i = 0; i < nroots_; ++i)
      if (crossed(g_prev_[i], g[i])) return true;
    return false;
  }

  // Takes one grid step; returns true when it stopped at a zero crossing instead.
  bool step() {
    const double next = grid(k_ + 1);
    const bool last = next >= t_stop_ - 1e-9 * dt_;
    const double t_end = last ? t_stop_ : next;
    // At the run's end within rounding of a grid point, the grid's step (its end reported
    // as t_final): a continued run goes on from that grid point as the one-shot run does.
    double h = (last && t_stop_ == run_end_ && std::abs(next - t_stop_) <= 1e-9 * dt_ ? next : t_end) - t_;
    ensure_k1();
    x_prev_ = x_;
    f_prev_ = k1_;
    single_step(t_, x_prev_, f_prev_, h, x_);
    bool root = false;
    if (nroots_ > 0) {
      eval_roots(t_ + h, x_, g_new_);
      if (any_crossed(g_new_)) {
        // Bisect the step length: [lo, hi] brackets the first crossing.
        double lo = 0.0, hi = h;
        while (hi - lo > 1e-12 * h) {
          const double mid = 0.5 * (lo + hi);
          single_step(t_, x_prev_, f_prev_, mid, trial_);
          eval_roots(t_ + mid, trial_, g_new_);
          if (any_crossed(g_new_))
            hi = mid;
          else
            lo = mid;
        }
        h = hi;
        single_step(t_, x_prev_, f_prev_, h, x_);
        eval_roots(t_ + h, x_, g_new_);
        for (int i = 0; i < nroots_; ++i)
          dirs_[static_cast<std::size_t>(i)] = crossed(g_prev_[i], g_new_[i]) ? (g_new_[i] > g_prev_[i] ? 1 : -1) : 0;
        root = true;
      }
      g_prev_ = g_new_;
    }
    k1_valid_ = false;
    t_prev_ = t_;
    t_ = root ? t_ + h : t_end;
    if (!root && t_end >= next - 1e-9 * dt_) ++k_;  // a step to a breakpoint before the grid point is not one
    ++stats_.steps;
    stats_.last_step = h;
    for (Eigen::Index i = 0; i < x_.size(); ++i)
      if (!std::isfinite(x_[i]))
        throw SimulationError(std::string(rk4_ ? "RK4" : "Euler") + " blew up at t = " + fmt_number(t_) + ": " +
                              sys_.describe_state(static_cast<int>(i)) + " is not finite (step size " + fmt_number(h) +
                              "). The step is probably beyond the method's stability limit: "
                              "try a smaller dt (--dt) or --solver bdf");
    if (!root) sys_.step_accepted(t_, x_.data());
    return root;
  }

  // The step grid: t_k = origin_ + k dt_ for the whole run (a continued run keeps it).
  double grid(long k) const { return origin_ + static_cast<double>(k) * dt_; }

  double dt_, origin_, run_end_;
  bool rk4_, resume_on_grid_;
  OdeSystem& sys_;
  bool started_ = false, k1_valid_ = false, root_pending_ = false;
  double t_ = 0.0, t_prev_ = 0.0, t_stop_ = 0.0;
  long k_ = 0;
  int nroots_ = 0;
  Eigen::VectorXd x_, x_prev_, f_prev_, k1_, k2_, k3_, k4_, tmp_, trial_, g_prev_, g_new_;
  std::vector<int> dirs_;
  SolverStats stats_;
};

}  // namespace

std::unique_ptr<Integrator> make_fixed_step_integrator(const SolverSettings& s, OdeSystem& sys) {
  return std::make_unique<FixedStepIntegrator>(s, sys);
}

}  // namespace blocksim
