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

#include <string>
#include <vector>

#include "framework/compiled_diagram.hpp"
#include "framework/run_context.hpp"
#include "framework/settings.hpp"
#include "framework/stiffness.hpp"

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

struct LinearModel {
  double t = 0.0;
  std::vector<std::string> states, inputs, outputs;  // "plant.x[2]", "disturbance.y[0]", ...
  Eigen::MatrixXd A, B, C, D;
  std::vector<Mode> modes;  // of A, with the blocks that own the states taking part
  nlohmann::json to_json() const;
  std::string to_text() const;
};

// About (t, x) with ctx's modes and segment as they are.
LinearModel linearize(RunContext& ctx, double t, const Eigen::VectorXd& x, const std::vector<ScalarSignal>& inputs,
                      const std::vector<ScalarSignal>& outputs);

// Runs the diagram with `settings` from t_start to t (none when t == t_start) and
// linearizes there. Throws SimulationError when the run does not reach t.
LinearModel linearize_at(const CompiledDiagram& d, const SimulationSettings& settings, double t,
                         const std::vector<ScalarSignal>& inputs, const std::vector<ScalarSignal>& outputs);

}  // namespace blocksim
