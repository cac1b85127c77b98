// Fixed-step explicit methods: classical fourth-order Runge-Kutta and explicit Euler.
//
// Steps lie on a uniform grid t_seg + k dt from the start of each segment; only the last
// step before a breakpoint (or t_final) is shortened to land on it. Output times between
// grid points are interpolated -- cubic Hermite for RK4 (third order, using the slope at
// the step's end, which is the next step's first stage and so costs nothing extra), linear
// for Euler -- so the output interval never changes the steps and the stability of the
// method is exactly that of its step dt. Work vectors are sized once.
#include <cmath>

#include "framework/diagnostics.hpp"
#include "framework/integrator.hpp"
#include "framework/params.hpp"

namespace blocksim {
namespace {

class FixedStepIntegrator final : public Integrator {
 public:
  FixedStepIntegrator(const SolverSettings& s, OdeSystem& sys)
      : dt_(s.dt), rk4_(s.method == "rk4"), sys_(sys) {
    const int n = sys.size();
    for (Eigen::VectorXd* v : {&x_, &x_prev_, &f_prev_, &k1_, &k2_, &k3_, &k4_, &tmp_})
      v->setZero(n);
  }

  void start(double t0, const Eigen::Ref<const Eigen::VectorXd>& x0, double t_stop) override {
    if (started_) ++stats_.restarts;
    started_ = true;
    x_ = x0;
    t_seg_ = t_prev_ = t_ = t0;
    k_ = 0;
    t_stop_ = t_stop;
    k1_valid_ = false;
  }

  void advance(double tout, Eigen::Ref<Eigen::VectorXd> x) override {
    if (tout > t_stop_) tout = t_stop_;
    const double eps = 1e-9 * dt_;
    while (t_ < tout - eps) step();
    if (std::abs(t_ - tout) <= eps) {
      x = x_;
      return;
    }
    // tout lies inside the last step [t_prev_, t_].
    const double h = t_ - t_prev_;
    const double s = (tout - t_prev_) / h;
    if (!rk4_) {
      x = (1.0 - s) * x_prev_ + s * x_;
      return;
    }
    ensure_k1();  // slope at the step's end
    const double h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s);
    const double h01 = s * s * (3 - 2 * s), h11 = s * s * (s - 1);
    x = h00 * x_prev_ + (h10 * h) * f_prev_ + h01 * x_ + (h11 * h) * k1_;
  }

  double current_time() const override { return t_; }
  SolverStats stats() const override { return stats_; }

 private:
  void eval(double t, const Eigen::VectorXd& x, Eigen::VectorXd& k) {
    ++stats_.rhs_evals;
    const int r = sys_.rhs(t, x.data(), k.data());
    if (r != 0)
      throw SimulationError(std::string(rk4_ ? "RK4" : "Euler") + " failed at t = " +
                            fmt_number(t) + " (step size " + fmt_number(dt_) +
                            "): " + sys_.last_fault() +
                            ". Try: a smaller dt (--dt), or an implicit solver (--solver bdf)");
  }
  void ensure_k1() {
    if (!k1_valid_) eval(t_, x_, k1_);
    k1_valid_ = true;
  }

  void step() {
    const double next = t_seg_ + static_cast<double>(k_ + 1) * dt_;
    const bool last = next >= t_stop_ - 1e-9 * dt_;
    const double t_end = last ? t_stop_ : next;
    const double h = t_end - t_;
    ensure_k1();
    x_prev_ = x_;
    f_prev_ = k1_;
    if (!rk4_) {
      x_.noalias() += h * k1_;
    } else {
      tmp_ = x_ + (0.5 * h) * k1_;
      eval(t_ + 0.5 * h, tmp_, k2_);
      tmp_ = x_ + (0.5 * h) * k2_;
      eval(t_ + 0.5 * h, tmp_, k3_);
      tmp_ = x_ + h * k3_;
      eval(t_ + h, tmp_, k4_);
      x_ += (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
    }
    k1_valid_ = false;
    t_prev_ = t_;
    t_ = t_end;
    ++k_;
    ++stats_.steps;
    stats_.last_step = h;
    for (Eigen::Index i = 0; i < x_.size(); ++i)
      if (!std::isfinite(x_[i]))
        throw SimulationError(std::string(rk4_ ? "RK4" : "Euler") + " blew up at t = " +
                              fmt_number(t_) + ": " + sys_.describe_state(static_cast<int>(i)) +
                              " is not finite (step size " + fmt_number(h) +
                              "). The step is probably beyond the method's stability limit: "
                              "try a smaller dt (--dt) or --solver bdf");
  }

  double dt_;
  bool rk4_;
  OdeSystem& sys_;
  bool started_ = false, k1_valid_ = false;
  double t_ = 0.0, t_prev_ = 0.0, t_seg_ = 0.0, t_stop_ = 0.0;
  long k_ = 0;
  Eigen::VectorXd x_, x_prev_, f_prev_, k1_, k2_, k3_, k4_, tmp_;
  SolverStats stats_;
};

}  // namespace

std::unique_ptr<Integrator> make_fixed_step_integrator(const SolverSettings& s, OdeSystem& sys) {
  return std::make_unique<FixedStepIntegrator>(s, sys);
}

}  // namespace blocksim
