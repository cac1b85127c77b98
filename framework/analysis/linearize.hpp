// Linearization of a diagram about a point of its trajectory:
//
//   dx/dt ~ A dx + B du,   dy ~ C dx + D du
//
// x the continuous states, u chosen signals (each an output port, or one element of it,
// "cut open": a perturbation added where it is computed reaches everything downstream, as
// Simulink's linear-analysis input points do), y chosen signals. The matrices are central
// differences of the engine's own right-hand side and outputs, with the blocks' modes as
// they are at the point (a saturation that is saturated there stays saturated).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

#include "framework/solve/compiled_diagram.hpp"
#include "framework/solve/run_context.hpp"
#include "framework/solve/settings.hpp"
#include "framework/analysis/stiffness.hpp"

namespace blocksim {

// One scalar signal: an element of an output port.
struct ScalarSignal {
  std::string name;  // "plant.y[1]"
  int offset = 0;    // in the signal buffer
};

// "block.port" (every element) or "block.port[i]"; throws InputError naming `option` and
// the known ports of the block.
std::vector<ScalarSignal> resolve_scalar_signals(const CompiledDiagram& d, const std::vector<std::string>& names,
                                                 const std::string& option);

// How the operating point was found by trim(): Newton on dx/dt = 0.
struct TrimInfo {
  int iterations = 0;
  double residual = 0.0;  // max |dx/dt| at the point found
};

struct LinearModel {
  double t = 0.0;
  Eigen::VectorXd x;                                 // the operating point's state
  std::optional<TrimInfo> trim;                      // set when the point is a trimmed equilibrium
  std::vector<std::string> states, inputs, outputs;  // "plant.x[2]", "disturbance.y[0]", ...
  Eigen::MatrixXd A, B, C, D;
  std::vector<Mode> modes;  // of A, with the blocks that own the states taking part
  nlohmann::json to_json() const;
  std::string to_text() const;
};

// About (t, x) with ctx's modes and segment as they are.
LinearModel linearize(RunContext& ctx, double t, const Eigen::VectorXd& x, const std::vector<ScalarSignal>& inputs,
                      const std::vector<ScalarSignal>& outputs);

// An equilibrium near x0: Newton's method on f(t, x) = dx/dt = 0 with the time, the modes
// and every signal not computed from the state held (so sources keep their value at t), the
// Jacobian by central differences, the step by a minimum-norm least-squares solve (a
// singular Jacobian, e.g. an integrator whose state is free, still gives a step), halved
// while it does not reduce max |f|. Throws SimulationError, with the residual reached,
// when max |f| does not fall below `tol` within `max_iterations`.
Eigen::VectorXd trim(RunContext& ctx, double t, const Eigen::VectorXd& x0, TrimInfo& info, double tol = 1e-9,
                     int max_iterations = 50);

// Where to linearize: the state the run reaches at t (default), a given state, and/or the
// equilibrium trim() finds from it.
struct OperatingPoint {
  std::optional<Eigen::VectorXd> state;  // replaces the run's state at t (size checked)
  bool trim = false;
};

// Runs the diagram with `settings` from t_start to t (none when t == t_start) and
// linearizes there (or at the operating point `at` asks for). Throws SimulationError when
// the run does not reach t or the trim fails, InputError when the given state has the
// wrong size.
LinearModel linearize_at(const CompiledDiagram& d, const SimulationSettings& settings, double t,
                         const std::vector<ScalarSignal>& inputs, const std::vector<ScalarSignal>& outputs,
                         const OperatingPoint& at = {});

// Frequency response of one input -> output pair: G(jw) = C (jw I - A)^-1 B + D.
struct FrequencyResponse {
  std::string input, output;
  std::vector<double> omega;                    // rad/s, increasing
  std::vector<double> magnitude_db, phase_deg;  // phase unwrapped from the lowest frequency
  // Classical margins of G taken as the loop transfer of a negative-feedback loop:
  // gain crossover |G| = 1 (phase margin = 180 + phase there), phase crossover at
  // phase = -180 (mod 360) (gain margin = -|G| in dB there). Empty when there is no
  // crossing in the frequency range; the first crossing counts.
  std::optional<double> gain_crossover, phase_margin_deg;
  std::optional<double> phase_crossover, gain_margin_db;
};

// `omega`: log-spaced from `from` to `to` with `points` frequencies.
std::vector<double> log_frequencies(double from, double to, int points);
FrequencyResponse frequency_response(const LinearModel& m, int input, int output, const std::vector<double>& omega);

}  // namespace blocksim
