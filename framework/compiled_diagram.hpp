// CompiledDiagram: a checked diagram turned into integers, ready to be integrated.
//
// Building resolves every name to an index: each output port owns a slot in one signal
// buffer, each input reads the slot of the output that drives it, each block owns a slice
// of the global state vector. Outputs are evaluated in a topological order of the
// direct-feedthrough graph (an algebraic loop is rejected when the diagram is loaded), then
// the derivatives. The right-hand side walks that precomputed schedule and allocates
// nothing.
//
// Two schedules are kept: the full one (every output, for logging) and the one the
// right-hand side needs (only outputs that some state's derivative depends on).
#pragma once

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

#include "framework/block.hpp"
#include "framework/integrator.hpp"

namespace blocksim {

struct PortId {
  int block = -1;
  int port = -1;
  bool valid() const { return block >= 0; }
  bool operator==(const PortId&) const = default;
};

// The wiring of a diagram: blocks, their names and what drives each input.
struct Wiring {
  std::vector<std::shared_ptr<void>> libraries;  // plugins whose code the blocks run (outlive them)
  std::vector<std::string> names;
  std::vector<std::string> types;
  std::vector<std::unique_ptr<Block>> blocks;
  std::vector<std::vector<PortId>> sources;  // sources[b][i]: output driving input i of b
};

// Output ports that form a direct-feedthrough cycle, in order (empty: none).
std::vector<PortId> find_algebraic_loop(const Wiring& w);

struct LoggedSignal {
  std::string name;  // "block.port"
  int offset = 0;    // in the signal buffer
  int size = 0;
};

class CompiledDiagram final : public OdeSystem {
 public:
  // `logs` lists output ports to record; empty means every output port.
  CompiledDiagram(std::string name, Wiring wiring, const std::vector<PortId>& logs);

  const std::string& name() const { return name_; }
  int num_blocks() const { return static_cast<int>(w_.blocks.size()); }
  const Block& block(int b) const { return *w_.blocks[static_cast<std::size_t>(b)]; }
  const std::string& block_name(int b) const { return w_.names[static_cast<std::size_t>(b)]; }
  const std::string& block_type(int b) const { return w_.types[static_cast<std::size_t>(b)]; }
  int find_block(const std::string& name) const;  // -1 when absent
  int state_offset(int b) const { return x_offset_[static_cast<std::size_t>(b)]; }

  // --- OdeSystem ---
  int size() const override { return nx_; }
  int rhs(double t, const double* x, double* xdot) override;
  std::string describe_state(int i) const override;
  int num_roots() const override { return nzc_; }
  int roots(double t, const double* x, double* g) override;

  // --- modes and events ---
  // Lets every block with modes choose them consistently with (t, x), repeating until
  // none changes; `crossed` (num_roots() entries, +1/-1/0) says which zero crossings
  // triggered this call, nullptr at a start or a time breakpoint. Blocks may reset their
  // states in x. Counts an event for each triggered zero crossing. Throws
  // SimulationError when the modes do not settle.
  void update_modes(double t, Eigen::Ref<Eigen::VectorXd> x, const int* crossed);
  void reset_modes();
  // Events so far: per block, per zero-crossing name.
  struct EventCount {
    std::string block, kind;
    long count = 0;
  };
  const std::vector<EventCount>& event_counts() const { return events_; }
  long total_events() const;
  // The block whose zero crossing `i` (global index) is.
  const std::string& zero_crossing_block(int i) const;

  void initial_state(Eigen::Ref<Eigen::VectorXd> x0) const;
  // Evaluates every output at (t, x); the results are readable with signal().
  // Returns false (and sets last_fault()) when an output is not finite.
  bool eval_outputs(double t, const double* x);
  // Evaluates only the logged outputs and what they depend on (for recording rows).
  bool eval_logged(double t, const double* x);
  Eigen::Map<const Eigen::VectorXd> signal(PortId p) const;
  Eigen::Map<const Eigen::VectorXd> signal(const std::string& block, const std::string& port) const;

  // Sorted, distinct time breakpoints of all blocks in (t0, t1).
  std::vector<double> breakpoints(double t0, double t1) const;
  // Blocks are shown times strictly before `t_end` (the left limit at t_end) until the
  // next call: keeps every integration segment smooth up to its breakpoint.
  void set_segment_end(double t_end);

  const std::vector<LoggedSignal>& logged() const { return logged_; }
  std::vector<std::string> logged_columns() const;  // "block.port[i]"
  // Copies the logged signals (after eval_outputs) into `row`, which has
  // logged_width() elements.
  void copy_logged(double* row) const;
  int logged_width() const { return logged_width_; }

  long rhs_evals() const { return rhs_evals_; }
  void reset_counters();
  const std::string& last_fault() const { return fault_; }

 private:
  struct Node {  // one output port in the schedule
    int block, port, offset, size;
  };
  void eval_nodes(const std::vector<Node>& order, double t, const double* x);
  bool locate_fault(double t, const double* xdot, bool with_derivatives);
  double block_time(double t) const { return t < seg_end_ ? t : seg_end_left_; }

  std::string name_;
  Wiring w_;
  int nx_ = 0;
  std::vector<int> x_offset_;
  std::vector<std::vector<int>> out_offset_;  // [block][port] -> signal offset
  std::vector<double> signals_;
  std::vector<double> zeros_;
  std::vector<InputSlot> slots_;  // all input slots, contiguous
  std::vector<Context> ctx_;
  std::vector<Node> full_order_, rhs_order_, log_order_;
  std::vector<int> stateful_;
  int nzc_ = 0, nmodes_ = 0;
  std::vector<int> zc_offset_, mode_offset_, zc_blocks_, mode_blocks_;
  std::vector<int> modes_;
  Eigen::VectorXi mode_scratch_;
  std::vector<int> no_crossing_;
  std::vector<EventCount> events_;  // one per zero-crossing function
  std::vector<std::size_t> zc_event_index_;
  std::vector<LoggedSignal> logged_;
  int logged_width_ = 0;
  double seg_end_, seg_end_left_;
  long rhs_evals_ = 0;
  std::string fault_;
};

}  // namespace blocksim
