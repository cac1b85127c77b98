// WriterThread: computes the logged signals of a run and writes them, on a thread of its
// own, while the solver goes on.
//
// Recording a row costs two things: evaluating the logged outputs at (t, x) (a pass over
// the diagram, as costly as a right-hand side) and formatting / compressing / writing it.
// With a WriterThread the solver's thread only copies, into a StateBlock, the row's state
// (or, with CVODE, the polynomial of the step the rows lie in, once for all of them: see
// dense_output.hpp) with the blocks' modes and the segment end; the writer thread
// interpolates and evaluates those states in a RunContext of its own (the diagram is
// const and shareable) and hands the rows to the inner sink. The values are the same to
// the bit: outputs are a function of (t, x, modes, segment end), and the interpolation is
// CVODE's. Memory: `buffers` blocks of states and one of rows.
//
// When the writer is behind (busy, with 16 blocks waiting), the solver's thread
// evaluates the rows of the block it hands over itself, in its own context, with each
// row's modes and segment end (StateBlock::evaluate): a run that logs faster than one
// thread evaluates (many rows a step) then uses both cores, and the writer only copies
// those rows. Sixteen, not two: a writer that keeps pace on average is still behind for a
// moment while it writes a file's chunk, and a block the solver evaluates then costs the
// solver what the writer would have done for free (bench/README.md, section 4, measures
// the shares).
//
// A non-finite output found there ends the run as it would have on the solver's thread:
// the next hand-off (or drain()) throws SimulationError with the block, port and time,
// and no row from it on is written.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "framework/solve/result_sink.hpp"

namespace blocksim {

struct NordsieckStep;
class RunContext;

// The states of rows still to be evaluated. A row holds its state, or the polynomial of the
// integrator's step it lies in (dense_output.hpp): a step's polynomial is copied in once
// for all its rows, and the writer evaluates it at each row's time.
class StateBlock {
 public:
  StateBlock() = default;
  StateBlock(int nx, int nmodes, std::size_t capacity);
  void append(double t, long grid, RowKind kind, const double* x, const int* modes, double seg_end);
  // Copies a step's polynomial in, for the rows append_in_step() adds after it; false when
  // the block has no room left for it (hand the block over first).
  bool add_step(const NordsieckStep& p);
  // The serial of the last step added (NordsieckStep::serial; -1: none since clear()).
  long last_step_serial() const { return last_serial_; }
  // A row whose state is the last added step's polynomial at t.
  void append_in_step(double t, long grid, RowKind kind, const int* modes, double seg_end);
  // Row i's state: x(i), or the polynomial of its step at t(i), written to `scratch` (nx values).
  const double* state(std::size_t i, double* scratch) const;
  std::size_t size() const { return n_; }
  std::size_t capacity() const { return capacity_; }
  bool empty() const { return n_ == 0; }
  bool full() const { return n_ >= capacity_; }
  void clear();
  void swap(StateBlock& o) noexcept;
  // Asks for the cache lines the next append() writes, for writing (see append()).
  void prefetch_next() const;
  double t(std::size_t i) const { return t_[i]; }
  long grid(std::size_t i) const { return grid_[i]; }
  RowKind kind(std::size_t i) const { return kind_[i]; }
  const double* x(std::size_t i) const { return x_.get() + i * static_cast<std::size_t>(nx_); }
  const int* modes(std::size_t i) const { return modes_.get() + i * static_cast<std::size_t>(nm_); }
  double segment_end(std::size_t i) const { return seg_end_[i]; }

  // Row i's logged signals, evaluated in `ctx` with the row's modes and segment end (left
  // set there) and its state (interpolated into `scratch`, nx values): false at a
  // non-finite output (ctx.last_fault() says which). The writer's loop and evaluate() use it.
  bool eval_row(RunContext& ctx, std::size_t i, double* scratch) const;
  // Evaluates the logged signals of every row in `ctx` (RunContext::eval_logged with the
  // row's modes and segment end; ctx's own are put back after) and keeps them in the
  // block, `width` values a row: the solver's thread does this when the writer is behind
  // (WriterThread::write_states). Stops at a non-finite output: the rows before it keep
  // their values, fault() says what and where.
  void evaluate(RunContext& ctx, int width);
  bool evaluated() const { return evaluated_; }
  std::size_t evaluated_rows() const { return n_evaluated_; }
  const double* values(std::size_t i) const { return values_.get() + i * static_cast<std::size_t>(width_); }
  const std::string& fault() const { return fault_; }

 private:
  int nx_ = 0, nm_ = 0;
  std::size_t capacity_ = 0, n_ = 0;
  // Allocated at full capacity and not filled: appending writes in place (no growth check),
  // and a block's pages are touched only when rows are written to it (the writer's pool
  // of blocks is mostly a reserve: it keeps pace, and the most recently freed block is
  // reused first).
  std::unique_ptr<double[]> t_, x_, seg_end_;
  std::unique_ptr<long[]> grid_;
  std::unique_ptr<RowKind[]> kind_;
  std::unique_ptr<int[]> modes_;
  void prefetch_next_state() const;
  // Writes row n_'s time, grid index, kind, modes, segment end and step; returns its index.
  std::size_t begin_row(double t, long grid, RowKind kind, const int* modes, double seg_end, int step);
  // Steps: per row, the index of its step (-1: x(i) holds its state); per step, its tn, h,
  // q and where its q + 1 vectors are in the arena (4 states' worth of values per row:
  // room for about 80 steps of order 5 before the block must go).
  std::unique_ptr<int[]> step_of_;
  std::unique_ptr<double[]> step_tn_, step_h_, arena_;
  std::unique_ptr<int[]> step_q_;
  std::unique_ptr<std::size_t[]> step_at_;
  std::size_t n_steps_ = 0, arena_used_ = 0, arena_size_ = 0;
  long last_serial_ = -1;
  // Rows evaluated by evaluate(): their values (made at the first call), how many, and the
  // fault that stopped it; a row's interpolated state and the context's own modes meanwhile.
  std::unique_ptr<double[]> values_;
  int width_ = 0;
  bool evaluated_ = false;
  std::size_t n_evaluated_ = 0;
  std::string fault_;
  std::unique_ptr<double[]> x_scratch_;
  std::unique_ptr<int[]> own_modes_;
};

class WriterThread final : public ResultSink {
 public:
  // Rows per block of states handed over: small, so that the writer keeps pace with the
  // solver and a run's last rows are evaluated soon after its last step (the rows
  // themselves go to the inner sink in blocks of `capacity`, see begin_states).
  static constexpr std::size_t kStateRows = 128;

  // `progress` (optional) gets the progress reports, on the solver's thread. `buffers`
  // blocks of kStateRows states may wait for the writer (the solver waits when all do).
  explicit WriterThread(ResultSink& inner, ResultSink* progress = nullptr, int buffers = 32);
  ~WriterThread() override;
  WriterThread(const WriterThread&) = delete;
  WriterThread& operator=(const WriterThread&) = delete;

  WriterThread* as_writer_thread() override { return this; }
  // Called by the simulator instead of begin(): the rows' states come from this diagram;
  // rows go to the inner sink `capacity` at a time. Returns an empty block of states of
  // the shape write_states() takes.
  StateBlock begin_states(const CompiledDiagram& diagram, const LogLayout& layout, std::size_t capacity);
  // Trades the block for a free one (waits while none is free), leaving `states` empty.
  // With `solver_ctx` (the solver's context), when the writer has `share_after` blocks or
  // more still to evaluate, the rows of this one are evaluated here first
  // (StateBlock::evaluate): the two threads share the work of a run that logs faster than
  // one thread evaluates. A non-finite output found here is thrown once the rows before
  // it are written.
  void write_states(StateBlock& states, RunContext* solver_ctx = nullptr);
  // Blocks waiting for the writer from which write_states() evaluates on the caller's
  // thread (default 16; 0: always, for tests).
  void set_share_after(std::size_t blocks) { share_after_ = blocks; }
  // Rows write_states() evaluated on the caller's thread so far (read on that thread).
  std::size_t rows_evaluated_by_caller() const { return caller_rows_; }
  // Waits until every state handed over is evaluated and its row written to the inner
  // sink; rethrows the writer's error.
  void drain();
  std::size_t rows_written() const;

  // Only simulate() drives a WriterThread, with states: rows evaluated elsewhere are refused.
  void write(const RowBlock& rows) override;
  void progress(const RunProgress& p) override;
  void finish(const SimulationResult& r) override;

 private:
  struct State;
  ResultSink& inner_;
  ResultSink* progress_;
  int buffers_;
  std::size_t share_after_ = 16;
  std::size_t caller_rows_ = 0;
  std::unique_ptr<State> s_;
};

}  // namespace blocksim
