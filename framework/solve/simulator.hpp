// Simulator: integrates a compiled diagram from t_start to t_final with one integrator,
// segment by segment between the blocks' time breakpoints, and records the logged signals
// on the output grid. At a breakpoint it records two rows with the same time: the left
// limit (just before the jump) and the value after it.
//
// A failed run keeps what it computed: simulate() never throws for a run-time failure; it
// returns the rows so far with complete = false and the reason.
//
// The diagram is const: simulations of one CompiledDiagram may run on several threads at
// once, each with its own RunContext.
#pragma once

#include <string>
#include <vector>

#include "framework/solve/compiled_diagram.hpp"
#include "framework/solve/integrator.hpp"
#include "framework/solve/result_sink.hpp"
#include "framework/solve/run_context.hpp"
#include "framework/solve/settings.hpp"

namespace blocksim {

struct SimulationResult {
  // The rows, when the run kept them in memory (a MemorySink; simulate() without a sink).
  std::vector<std::string> columns;  // logged signal elements (without "t")
  std::vector<double> times;
  std::vector<RowKind> kinds;  // per row: a sample, or the row before / after an event
  std::vector<double> values;  // row-major, columns.size() per row (NaN: not due)
  std::size_t row_count = 0;   // rows recorded (also when they streamed to a sink)
  bool complete = false;
  std::string failure;  // why the run stopped early
  double t_reached = 0.0;
  SolverStats stats;
  long rhs_evals = 0;              // right-hand-side calls counted by the engine
  long time_events = 0;            // breakpoints passed (sample hits not counted)
  long sample_hits = 0;            // instants where discrete blocks sampled (and nothing else happened)
  long state_events = 0;           // zero crossings located
  std::vector<EventCount> events;  // per block and zero-crossing name
  Eigen::VectorXd x_final;         // the state where the run ended (t_reached)
  std::vector<int> modes_final;    // and the modes there
  nlohmann::json final_state;      // both by block (saved_state.hpp): final_state.json
  double wall_time = 0.0;          // integration only, seconds
  std::size_t rows() const { return row_count; }
  double at(std::size_t row, std::size_t col) const { return values[row * columns.size() + col]; }
  int column(const std::string& name) const;  // -1 when absent
};

// Runs the diagram in a fresh run context and keeps the rows in memory. `stop` is checked
// at every right-hand-side evaluation and output point: a requested stop ends the run
// (incomplete, "interrupted by a signal") with the rows computed so far.
SimulationResult simulate(const CompiledDiagram& diagram, const SimulationSettings& settings, StopToken stop = {});
// The same in a given run context (reset first): reusing one avoids its allocations.
SimulationResult simulate(RunContext& context, const SimulationSettings& settings, StopToken stop = {});

// Streams the rows to `sink` instead (in blocks of bounded size, see result_sink.hpp): the
// result has the outcome and statistics but no rows. sink.finish() is called whatever
// happens; a sink's OutputError ends the run as a failure ("cannot write results: ...").
SimulationResult simulate(const CompiledDiagram& diagram, const SimulationSettings& settings, ResultSink& sink,
                          StopToken stop = {});
SimulationResult simulate(RunContext& context, const SimulationSettings& settings, ResultSink& sink,
                          StopToken stop = {});

// The absolute tolerance of every state of `diagram` (settings.state_atol over atol).
// check_state_tolerances reports blocks that do not exist or sizes that do not match.
std::vector<double> state_tolerances(const SimulationSettings& settings, const CompiledDiagram& diagram);
void check_state_tolerances(const SimulationSettings& settings, const CompiledDiagram& diagram, Diagnostics& diags);
// With a fixed-step solver: why dt does not fit a discrete block's sample time (its
// period and offset must be whole multiples of dt), or "" when it does.
std::string fixed_step_sample_time_problem(const SimulationSettings& settings, const CompiledDiagram& diagram);

// Rows per block handed to a sink: about 256 KiB of values, at least 16 rows.
std::size_t rows_per_block(int width);

}  // namespace blocksim
