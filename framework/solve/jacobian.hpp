// DiagramJacobian: the closed loop's Jacobian df/dx, assembled from the blocks' own partial
// derivatives by the chain rule through the schedule.
//
// A signal y_p of block b depends on x through b's states and through the inputs it reads
// directly:   dy_p/dx = dh_p/dx_b + sum_i dh_p/du_i * dy_src(i)/dx
// and a state derivative through b's states and all its inputs:
//             df_b/dx = df_b/dx_b + sum_i df_b/du_i * dy_src(i)/dx.
// Walking the output schedule in order gives every dy/dx before it is read. Each signal
// element and each state row keeps a sparse row whose pattern is found once, when this is
// built (the union of what its terms can reach); evaluating is a sparse accumulation with
// no allocation. A block that provides calc_jacobian is asked for its parts; one that does
// not is differenced on its own states and inputs only (forward differences, one block
// evaluation per state and input element), so the structure stays exact either way.
//
// The result is CSC (the pattern the integrator gets once, values at each Jacobian), with
// every diagonal entry present (CVODE forms I - gamma J).
#pragma once

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

#include "framework/core/block.hpp"
#include "framework/solve/integrator.hpp"

namespace blocksim {

class RunContext;

class DiagramJacobian {
 public:
  explicit DiagramJacobian(RunContext& rc);
  DiagramJacobian(const DiagramJacobian&) = delete;
  DiagramJacobian& operator=(const DiagramJacobian&) = delete;

  const SparsePattern& pattern() const { return pattern_; }
  // Values at (t, x) in the pattern's order. Evaluates the outputs at (t, x) first. Returns
  // 0, or 1 (and sets the run context's last fault) when a value is not finite.
  int evaluate(double t, const double* x, const double* state_scale, double* values);

  // Blocks of the diagram that enter the Jacobian without their own partial derivatives.
  std::vector<int> differenced_blocks() const;
  long evaluations() const { return evaluations_; }
  long block_evals() const { return block_evals_; }  // block calls made for differencing
  void reset_counters() { evaluations_ = block_evals_ = 0; }

  // For check-jacobian: the partial derivatives of one block at the last evaluation.
  // `block` must take part (have states or an output the derivatives read); null otherwise.
  const JacobianLayout* layout_of(int block) const;
  const double* values_of(int block) const;

 private:
  struct Member {  // one block that takes part
    int block = -1;
    bool analytic = false;
    std::unique_ptr<JacobianLayout> layout;
    long data = 0;                 // offset in vals_
    std::vector<int> ports;        // its output ports in the derivatives' schedule
    std::vector<int> port_value;   // offset of each in y0_ (same order as ports)
    int first_slot = 0;            // its inputs' slots in the run context
    std::vector<char> live_input;  // per input: connected to a signal that depends on x
  };
  struct Term {
    long value;  // index into vals_
    int src;     // >= 0: a signal row; < 0: -1 - (global state column)
  };
  void difference(Member& m, const double* state_scale);
  // The constructor's phases: the blocks that take part and their work buffers, the rows
  // with their terms and patterns, the inputs worth differencing, the CSC pattern.
  void make_members();
  void build_rows();
  void mark_live_inputs();
  void build_csc();

  RunContext& rc_;
  std::vector<Member> members_;
  std::vector<int> member_of_;  // per block: index in members_ or -1
  std::vector<double> vals_;    // every member's parts
  // Rows: signal rows first (schedule order), then one per state.
  int num_signal_rows_ = 0;
  std::vector<int> signal_row_;   // per signal-buffer element: its row, or -1
  std::vector<long> term_start_;  // per row: its terms [term_start_[r], term_start_[r + 1])
  std::vector<Term> terms_;
  std::vector<long> pat_start_;  // per row: its pattern [pat_start_[r], pat_start_[r + 1])
  std::vector<int> pat_cols_;
  std::vector<double> pat_vals_;
  std::vector<long> csc_index_;  // per state-row pattern entry: its place in the CSC values
  SparsePattern pattern_;
  std::vector<double> work_;  // dense accumulator, zero between rows
  // Differencing workspace.
  std::vector<double> xbuf_, ubuf_, f0_, f1_, y0_, y1_;
  std::vector<InputSlot> slots_;
  long evaluations_ = 0, block_evals_ = 0;
};

}  // namespace blocksim
