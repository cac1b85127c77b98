// CompiledDiagram: a checked diagram turned into integers, ready to be integrated.
//
// Building resolves every name to an index: each output port owns a slot in one signal
// buffer, each input reads the slot of the output that drives it, each block owns a slice
// of the global state vector. Outputs are evaluated in a topological order of the
// direct-feedthrough graph (an algebraic loop is rejected when the diagram is loaded), then
// the derivatives. The right-hand side walks that precomputed schedule and allocates
// nothing.
//
// Three schedules are kept: the full one (every output), the one the right-hand side needs
// (only outputs that some state's derivative or zero crossing depends on) and the one the
// logged signals need.
//
// A CompiledDiagram is const after building; a RunContext (run_context.hpp) evaluates it.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

#include "framework/core/block.hpp"

namespace blocksim {

struct PortId {
  int block = -1;
  int port = -1;
  bool valid() const { return block >= 0; }
  bool operator==(const PortId&) const = default;
};

// The wiring of a diagram: blocks, their names and what drives each input.
struct Wiring {
  std::vector<std::string> names;
  std::vector<std::string> types;
  std::vector<BlockPtr> blocks;              // each keeps its plugin's library loaded
  std::vector<std::vector<PortId>> sources;  // sources[b][i]: output driving input i of b
};

// Output ports that form a direct-feedthrough cycle, in order (empty: none).
std::vector<PortId> find_algebraic_loop(const Wiring& w);

struct LoggedSignal {
  std::string name;  // "block.port"
  int offset = 0;    // in the signal buffer
  int size = 0;
  int every = 1;  // sampled on every k-th output time (see output/result_sink.hpp)
};

// Zero-crossing events of one kind of one block, counted over a run.
struct EventCount {
  std::string block, kind;
  long count = 0;
};

class RunContext;

// The model: immutable once built, and safe to share between threads. Everything that
// changes while a diagram is simulated (signals, modes, counters, scratch memory) lives in a
// RunContext made from it; any number of run contexts can use one CompiledDiagram at once.
class CompiledDiagram final {
 public:
  // `logs` lists output ports to record; empty means every output port. `every[i]` is the
  // decimation of logs[i] (missing: 1); with `logs` empty, every[0] applies to all ports.
  CompiledDiagram(std::string name, Wiring wiring, const std::vector<PortId>& logs, const std::vector<int>& every = {});

  const std::string& name() const { return name_; }
  int num_blocks() const { return static_cast<int>(w_.blocks.size()); }
  const Block& block(int b) const { return *w_.blocks[static_cast<std::size_t>(b)]; }
  const std::string& block_name(int b) const { return w_.names[static_cast<std::size_t>(b)]; }
  const std::string& block_type(int b) const { return w_.types[static_cast<std::size_t>(b)]; }
  const Wiring& wiring() const { return w_; }
  int find_block(const std::string& name) const;                                // -1 when absent
  PortId find_output(const std::string& block, const std::string& port) const;  // throws when absent
  int state_offset(int b) const { return x_offset_[static_cast<std::size_t>(b)]; }
  int mode_offset(int b) const { return mode_offset_[static_cast<std::size_t>(b)]; }
  // Where output port p's values start in a run's signal buffer.
  int signal_offset(PortId p) const {
    return out_offset_[static_cast<std::size_t>(p.block)][static_cast<std::size_t>(p.port)];
  }

  int size() const { return nx_; }  // number of continuous states
  int num_roots() const { return nzc_; }
  int num_modes() const { return nmodes_; }
  int signal_size() const { return signal_size_; }
  std::string describe_state(int i) const;
  void initial_state(Eigen::Ref<Eigen::VectorXd> x0) const;
  // The block whose zero crossing `i` (global index) is, and the kinds of event counted.
  const std::string& zero_crossing_block(int i) const;
  const std::vector<EventCount>& event_kinds() const { return event_kinds_; }

  // Sorted, distinct time breakpoints of all blocks in (t0, t1), sample hits included;
  // `sample_only` (optional) gets, per breakpoint, 1 when it is nothing but sample hits.
  std::vector<double> breakpoints(double t0, double t1, std::vector<char>* sample_only = nullptr) const;
  // Whether some discrete block has a sample hit at t.
  bool sample_hit_at(double t) const;
  // Whether a time event or a sample hit lies at t.
  bool breakpoint_at(double t) const;
  // Instants closer than this to t are one breakpoint: closer than the solver can resolve
  // (a few ulp; CVODE says CV_TOO_CLOSE).
  static double breakpoint_tolerance(double t) { return 1e-12 * std::max(1.0, std::abs(t)); }
  // The blocks that read their inputs' past (Block::records_history()) and the shortest
  // delay any of them is known to keep (Block::history_step_limit(); 0: none).
  const std::vector<int>& history_blocks() const { return history_blocks_; }
  double min_history_delay() const { return min_delay_; }

  const std::vector<LoggedSignal>& logged() const { return logged_; }
  std::vector<std::string> logged_columns() const;  // "block.port[i]"
  int logged_width() const { return logged_width_; }

 private:
  // The constructor's layouts: state slices, modes and zero crossings, signal slots.
  void lay_out_states();
  void lay_out_modes();
  void lay_out_signals();
  friend class RunContext;
  friend class DiagramJacobian;
  struct Node {  // one output port in the schedule
    int block, port, offset, size;
  };

  std::string name_;
  Wiring w_;
  int nx_ = 0, signal_size_ = 0, max_input_ = 1;
  std::vector<int> x_offset_;
  std::vector<std::vector<int>> out_offset_;  // [block][port] -> signal offset
  // Where each input reads: signal offset, or -1 for an unconnected (zero) input.
  std::vector<std::vector<int>> in_offset_;
  // Every output; those the right-hand side and roots need; those the mode updates need
  // besides; those the logged signals need.
  std::vector<Node> full_order_, rhs_order_, mode_order_, log_order_;
  // The signals rhs_order_ writes, as merged [begin, end) spans: what the right-hand side checks.
  std::vector<std::pair<int, int>> rhs_spans_;
  std::vector<int> stateful_;
  // The right-hand side's work: stateful blocks with derivatives to compute, and the state
  // spans [begin, end) of those whose derivatives are zero (Block::derivatives_are_zero).
  std::vector<int> rate_blocks_;
  std::vector<std::pair<int, int>> still_spans_;
  int nzc_ = 0, nmodes_ = 0;
  std::vector<int> zc_offset_, mode_offset_, zc_blocks_, mode_blocks_;
  std::vector<int> history_blocks_;
  double min_delay_ = 0.0;
  std::vector<EventCount> event_kinds_;  // one per zero-crossing function, count 0
  std::vector<std::size_t> zc_event_index_;
  std::vector<LoggedSignal> logged_;
  int logged_width_ = 0;
  // Where each logged column reads in the signals (logged_width_ offsets): a row is one
  // gather, whatever the number and sizes of the logged ports.
  std::vector<int> logged_index_;
};

}  // namespace blocksim
