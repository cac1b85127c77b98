// What the benchmark sections share: timing helpers, the hand-written figure-5 loop the
// engine is compared with, figure 5 loaded for comparison, child processes.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <chrono>
#include <filesystem>
#include <string>
#include <utility>
#include <functional>
#include <vector>

#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/integrator.hpp"
#include "framework/solve/result_sink.hpp"
#include "framework/solve/simulator.hpp"
#include "framework/sweep/sweep_spec.hpp"

namespace blocksim::bench {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0);
double median(std::vector<double> ts);

template <class F>
double time_once(F&& f) {
  const auto t0 = Clock::now();
  f();
  return seconds_since(t0);
}

template <class F>
double median_time(int reps, F&& f) {
  std::vector<double> ts;
  for (int i = 0; i < reps; ++i) ts.push_back(time_once(f));
  return median(std::move(ts));
}

// The figure-5 loop (estimator 49, observer, NMPC law, saturation, reference,
// disturbance, plant) written by hand: states [q, qd, xh1, xh2, z], the engine's order.
class HandWrittenFig5 final : public OdeSystem {
 public:
  int size() const override { return 10; }
  const std::string& last_fault() const override { return fault_; }
  double b = 0.0;  // the disturbance of the current segment
  long evals = 0;

  static void model(const Eigen::Vector2d& q, const Eigen::Vector2d& qd, Eigen::Matrix2d& D, Eigen::Vector2d& h) {
    const double m1 = 10, l1 = 1, lc1 = 0.5, I1 = 10.0 / 12, m2 = 5, lc2 = 0.5, I2 = 5.0 / 12, g = 9.81;
    const double c2 = std::cos(q[1]), s2 = std::sin(q[1]), c12 = std::cos(q[0] + q[1]);
    D(0, 0) = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2 * l1 * lc2 * c2) + I1 + I2;
    D(0, 1) = D(1, 0) = m2 * (lc2 * lc2 + l1 * lc2 * c2) + I2;
    D(1, 1) = m2 * lc2 * lc2 + I2;
    const double hs = m2 * l1 * lc2 * s2;
    h[0] = -hs * qd[1] * qd[0] - hs * (qd[0] + qd[1]) * qd[1] + (m1 * lc1 + m2 * l1) * g * std::cos(q[0]) +
           m2 * lc2 * g * c12;
    h[1] = hs * qd[0] * qd[0] + m2 * lc2 * g * c12;
  }

  int rhs(double t, const double* xs, double* xd) override {
    ++evals;
    const double K1 = 10.0 / 3.0 * 1e6, K2 = 2500.0, L = 100.0, h1 = 1e4, h2 = 1e8;
    const Eigen::Vector2d q(xs[0], xs[1]), qd(xs[2], xs[3]), xh1(xs[4], xs[5]), xh2(xs[6], xs[7]), z(xs[8], xs[9]);
    const Eigen::Vector2d yr(1 - std::cos(t), 0.5 * (1 - std::cos(2 * t)));
    const Eigen::Vector2d yrd(std::sin(t), std::sin(2 * t));
    const Eigen::Vector2d yrdd(std::cos(t), 2 * std::cos(2 * t));
    const Eigen::Vector2d eta = L * ((xh2 - yrd) + K2 * (xh1 - yr) + K1 * z);
    Eigen::Matrix2d D0, D;
    Eigen::Vector2d h0, h;
    model(xh1, xh2, D0, h0);
    const Eigen::Vector2d u = D0 * (yrdd - K2 * (xh2 - yrd) - K1 * (xh1 - yr)) + h0 - eta;
    const Eigen::Vector2d us = u.cwiseMax(-500.0).cwiseMin(500.0);
    model(q, qd, D, h);
    const Eigen::Vector2d qdd = D.llt().solve(us + Eigen::Vector2d(b, b) - h);
    const Eigen::Vector2d xh2d = D0.llt().solve(us + eta - h0) + h2 * (q - xh1);
    xd[0] = qd[0], xd[1] = qd[1], xd[2] = qdd[0], xd[3] = qdd[1];
    xd[4] = xh2[0] + h1 * (q[0] - xh1[0]), xd[5] = xh2[1] + h1 * (q[1] - xh1[1]);
    xd[6] = xh2d[0], xd[7] = xh2d[1];
    xd[8] = xh1[0] - yr[0], xd[9] = xh1[1] - yr[1];
    return 0;
  }

 private:
  std::string fault_;
};

// The initial observer estimate of the hand-written loop (the diagram's x_hat0).
inline constexpr double kXhat0 = 0.1;

struct RunStats {
  long steps = 0, rhs = 0;
  double final_q0 = 0;
};

// The same segments (breakpoints 0.5 s and 4 s) and output grid the engine uses; every
// row stores the whole state (10 values) into memory reserved beforehand.
RunStats run_hand_written(const SolverSettings& settings, double out_dt, std::vector<double>& log,
                          double t_final = 5.0);

// Figure 5 as the engine runs it, made comparable: no saturation events (the hand-written
// loop clips), only the plant's angles logged (or the shipped diagram's list), output
// every 1 ms; peaking = false starts the observer at the plant's state.
LoadedDiagram fig5(const BlockRegistry& reg, bool peaking = true, bool shipped_log = false);

// `p` with nothing at it: the sinks create their files new, never over an existing one.
std::filesystem::path fresh(const std::filesystem::path& p);

// A sink that drops the rows (logging off still records t_start and t_final).
struct NullSink final : ResultSink {
  void write(const RowBlock&) override {}
};

// Runs `blocksim ARGS...` (or `program ARGS...`) and returns (wall seconds, peak resident
// set in MiB).
std::pair<double, double> run_process(const std::vector<std::string>& args, const std::string& program = "");

std::string slurp_file(const std::filesystem::path& p);

// A scratch folder for a section, removed with it.
class ScratchFolder {
 public:
  explicit ScratchFolder(const std::string& name);
  ~ScratchFolder();
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// The engine (each of `engines`, which runs the diagram with the settings it is given and
// returns the result) against the hand-written loop over the same 8 perturbed tolerances
// (rtol 1e-6 (1 + 1e-6 k)): per tolerance, `reps` runs of each alternating, the median of
// each summed. CVODE's step sequence on this loop is chaotic (perturbing rtol by 1e-7
// moves the step count by +-25 %), so the runs are compared per step.
struct PerStepTimes {
  std::vector<double> engine_time;  // per engine
  std::vector<long> engine_steps;
  double hand_time = 0;
  long hand_steps = 0;
  double ratio_to_hand(std::size_t e) const {
    return (engine_time[e] / static_cast<double>(engine_steps[e])) / (hand_time / static_cast<double>(hand_steps));
  }
};
inline constexpr int kPerturbedTolerances = 8;
PerStepTimes engine_against_hand_written(
    const SimulationSettings& base, double t_final, double out_dt, int reps,
    const std::vector<std::function<SimulationResult(const SimulationSettings&)>>& engines);

// Best wall time of a sweep with --jobs 1 and --jobs 2, alternating `reps` times, and
// whether the two summaries are the same bytes.
struct JobsTimes {
  double best[3] = {0, 1e30, 1e30};  // by jobs
  long runs = 0;
  bool same_summaries = false;
};
JobsTimes sweep_jobs_1_against_2(const SweepSpec& spec, const BlockRegistry& reg, const std::string& diagram, int reps,
                                 const std::filesystem::path& dir);

}  // namespace blocksim::bench
