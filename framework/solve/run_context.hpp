// RunContext: everything that changes while one diagram is simulated.
//
// A CompiledDiagram is the model: blocks, wiring and schedules, built once and const. A
// RunContext is one run of it: the signal buffer, the modes, the end of the current
// integration segment, the counters, the description of the last fault, and the scratch
// memory every block declared. Make one per simulation (or per thread): any number of
// them can evaluate one CompiledDiagram at the same time. Making one allocates; evaluating
// never does.
//
// A RunContext is the OdeSystem the integrators solve: rhs() evaluates the outputs the
// derivatives need, in schedule order, then every block's derivatives.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "framework/core/stop.hpp"
#include "framework/solve/compiled_diagram.hpp"
#include "framework/solve/integrator.hpp"

namespace blocksim {

// An amount added to one element of the signal buffer right after the block computing it,
// so everything downstream sees it: an input of a linearization (a connection cut open).
struct SignalPerturbation {
  int offset = 0;  // CompiledDiagram::signal_offset(port) + element
  double delta = 0.0;
};

class DiagramJacobian;

class RunContext final : public OdeSystem {
 public:
  explicit RunContext(const CompiledDiagram& diagram);
  ~RunContext() override;
  RunContext(const RunContext&) = delete;
  RunContext& operator=(const RunContext&) = delete;

  const CompiledDiagram& diagram() const { return d_; }

  // Back to the start of a run: initial modes, zero counters, no segment end, no fault.
  void reset();
  // The right-hand side fails (unrecoverably, with "interrupted") once a stop is requested.
  void set_stop_token(StopToken t) { stop_ = t; }

  // --- OdeSystem ---
  int size() const override { return d_.size(); }
  int rhs(double t, const double* x, double* xdot) override;
  const std::string& last_fault() const override { return fault_; }
  std::string describe_state(int i) const override { return d_.describe_state(i); }
  int num_roots() const override { return d_.num_roots(); }
  int roots(double t, const double* x, double* g) override;
  // The closed loop's Jacobian, assembled from the blocks' partial derivatives
  // (framework/solve/jacobian.hpp); built on first use.
  bool has_jacobian() const override { return true; }
  const SparsePattern& jacobian_pattern() override;
  int jacobian(double t, const double* x, const double* state_scale, double* values) override;
  DiagramJacobian& jacobian_assembler();
  // Block calls made to difference blocks without partial derivatives (0 before any
  // Jacobian).
  long jacobian_block_evals() const;

  // After an accepted step: the history blocks record their inputs (Block::record_history).
  void step_accepted(double t, const double* x) override;
  // The same at an event or a breakpoint, on either side (the outputs with the modes and
  // segment end as they are now); `jumped` (or null) gets, per history block, whether its
  // input jumped at t.
  void record_history(double t, const double* x, char* jumped = nullptr);

  // --- modes and events ---
  // Lets every block with modes choose them consistently with (t, x), repeating until
  // none changes; `crossed` (num_roots() entries, +1/-1/0) says which zero crossings
  // triggered this call, nullptr at a start or a time breakpoint. Blocks may reset their
  // states in x. Counts an event for each triggered zero crossing. Throws
  // SimulationError when the modes do not settle.
  void update_modes(double t, Eigen::Ref<Eigen::VectorXd> x, const int* crossed);
  // update_modes(t, x, nullptr) followed by eval_outputs(t, x), in one pass over the outputs
  // when no mode changes (a sampled subsystem's hit). Same results; same errors.
  bool update_modes_and_outputs(double t, Eigen::Ref<Eigen::VectorXd> x);
  // rhs(t, x, xdot) from the signals as they are, which must be those of an evaluation of
  // every output at (t, x) with the current modes (update_modes_and_outputs, eval_outputs).
  int derivatives_from_signals(double t, double* xdot);
  const std::vector<EventCount>& event_counts() const { return events_; }
  long total_events() const;

  // Evaluates every output at (t, x); the results are readable with signal().
  // Returns false (and sets last_fault()) when an output is not finite.
  bool eval_outputs(double t, const double* x);
  // Evaluates only the logged outputs and what they depend on (for recording rows).
  bool eval_logged(double t, const double* x);
  Eigen::Map<const Eigen::VectorXd> signal(PortId p) const;
  const double* signal_buffer() const { return signals_.data(); }  // CompiledDiagram::signal_offset
  Eigen::Map<const Eigen::VectorXd> signal(const std::string& block, const std::string& port) const;
  // Copies the logged signals eval_logged() gathered into `row` (logged_width() elements).
  void copy_logged(double* row) const;

  // Blocks are shown times strictly before `t_end` (the left limit at t_end) until the
  // next call: keeps every integration segment smooth up to its breakpoint.
  void set_segment_end(double t_end);

  long rhs_evals() const { return rhs_evals_; }
  // Scratch objects this context made: blocks that share one (declare_shared_scratch)
  // count once.
  std::size_t scratch_objects() const { return scratch_.size(); }

  // Perturbations applied by every evaluation while the list is not empty (none in a
  // simulation; blocksim linearize sets them). Set the list up once, then change deltas.
  std::vector<SignalPerturbation>& perturbations() { return perturb_; }

  // What outputs depend on besides (t, x): the blocks' modes and the segment end. A second
  // context given them evaluates the same outputs (rows computed on a writer thread).
  const std::vector<int>& modes() const { return modes_; }
  void set_modes(const int* modes) { std::copy(modes, modes + modes_.size(), modes_.begin()); }
  double segment_end() const { return seg_end_; }

 private:
  friend class DiagramJacobian;
  using Node = CompiledDiagram::Node;
  void eval_nodes(const std::vector<Node>& order, double t, const double* x);
  // update_modes' fixed point, evaluating `order` (which holds what mode blocks read).
  void settle_modes(const std::vector<Node>& order, double t, Eigen::Ref<Eigen::VectorXd> x, const int* crossed);
  // rhs' start: counts the evaluation; false (with the fault) once a stop is requested.
  bool begin_rhs(double t);
  int derivatives_and_check(double t, double* xdot);
  // After evaluating every output: false (and the fault located) when one is not finite.
  bool outputs_finite(double t);
  template <bool kPerturbed>
  void eval_nodes_impl(const std::vector<Node>& order, double t, const double* x);
  bool locate_fault(double t, const double* xdot, bool with_derivatives);
  double block_time(double t) const { return t < seg_end_ ? t : seg_end_left_; }

  const CompiledDiagram& d_;
  std::vector<double> signals_;
  std::vector<double> logged_row_;  // the logged values eval_logged() gathered
  std::vector<double> zeros_;
  std::vector<InputSlot> slots_;  // all input slots, contiguous
  std::vector<std::unique_ptr<ScratchBase>> scratch_;
  std::vector<ScratchBase*> scratch_ptrs_;  // per block, contiguous
  std::vector<Context> ctx_;                // one per block
  std::vector<int> modes_;
  Eigen::VectorXi mode_scratch_;
  std::vector<int> no_crossing_;
  std::vector<EventCount> events_;
  double seg_end_ = 0.0, seg_end_left_ = 0.0;
  long rhs_evals_ = 0;
  std::string fault_;
  StopToken stop_;
  std::vector<SignalPerturbation> perturb_;
  std::unique_ptr<DiagramJacobian> jac_;
};

}  // namespace blocksim
