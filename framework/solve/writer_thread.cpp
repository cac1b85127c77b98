#include "framework/solve/writer_thread.hpp"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <type_traits>
#include <utility>

#include "framework/solve/dense_output.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/solve/run_context.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {

namespace {

// A block is reused after the writer thread has read it, so its cache lines are in the
// other CPU's cache: the solver's first store to each of them waits for that CPU to give
// the line up, and the stores behind it wait too. Asking for the lines the next row writes
// for writing now, a row ahead of their use, moves that wait off the solver's path
// (bench/README.md, section 4, has what it saves).
inline void prefetch_for_write(const void* p) {
#if defined(__x86_64__) || defined(__i386__)
  // PREFETCHW (every x86-64 CPU of the last decade; a no-op hint on older ones): GCC
  // emits a plain read prefetch for __builtin_prefetch(p, 1) unless built for a CPU
  // that has it, and a read prefetch leaves the line shared.
  asm volatile("prefetchw %0" : : "m"(*static_cast<const char*>(p)));
#else
  __builtin_prefetch(p, 1, 3);
#endif
}

// The steps' arena: 4 states' worth of values per row (see writer_thread.hpp).
std::size_t arena_values(std::size_t capacity, int nx) { return 4 * capacity * static_cast<std::size_t>(nx); }

}  // namespace

StateBlock::StateBlock(int nx, int nmodes, std::size_t capacity)
    : nx_(nx),
      nm_(nmodes),
      capacity_(capacity),
      t_(std::make_unique_for_overwrite<double[]>(capacity)),
      x_(std::make_unique_for_overwrite<double[]>(capacity * static_cast<std::size_t>(nx))),
      seg_end_(std::make_unique_for_overwrite<double[]>(capacity)),
      grid_(std::make_unique_for_overwrite<long[]>(capacity)),
      kind_(std::make_unique_for_overwrite<RowKind[]>(capacity)),
      modes_(std::make_unique_for_overwrite<int[]>(capacity * static_cast<std::size_t>(nmodes))),
      step_of_(std::make_unique_for_overwrite<int[]>(capacity)),
      step_tn_(std::make_unique_for_overwrite<double[]>(capacity)),
      step_h_(std::make_unique_for_overwrite<double[]>(capacity)),
      arena_(std::make_unique_for_overwrite<double[]>(arena_values(capacity, nx))),
      step_q_(std::make_unique_for_overwrite<int[]>(capacity)),
      step_at_(std::make_unique_for_overwrite<std::size_t[]>(capacity)),
      arena_size_(arena_values(capacity, nx)),
      x_scratch_(std::make_unique_for_overwrite<double[]>(static_cast<std::size_t>(nx))),
      own_modes_(std::make_unique_for_overwrite<int[]>(static_cast<std::size_t>(nmodes))) {}

std::size_t StateBlock::begin_row(double t, long grid, RowKind kind, const int* modes, double seg_end, int step) {
  const std::size_t i = n_++;
  t_[i] = t;
  grid_[i] = grid;
  kind_[i] = kind;
  seg_end_[i] = seg_end;
  std::copy(modes, modes + nm_, modes_.get() + i * static_cast<std::size_t>(nm_));
  step_of_[i] = step;
  return i;
}

void StateBlock::append(double t, long grid, RowKind kind, const double* x, const int* modes, double seg_end) {
  if (n_ >= capacity_) throw std::length_error("StateBlock::append on a full block (hand it over first)");
  const std::size_t i = begin_row(t, grid, kind, modes, seg_end, -1);
  std::copy(x, x + nx_, x_.get() + i * static_cast<std::size_t>(nx_));
  prefetch_next();
  prefetch_next_state();
}

bool StateBlock::add_step(const NordsieckStep& p) {
  const std::size_t need = static_cast<std::size_t>(p.q + 1) * static_cast<std::size_t>(nx_);
  if (n_steps_ >= capacity_ || arena_used_ + need > arena_size_ || p.n != nx_) return false;
  const std::size_t k = n_steps_++;
  step_tn_[k] = p.tn;
  step_h_[k] = p.h;
  step_q_[k] = p.q;
  step_at_[k] = arena_used_;
  double* to = arena_.get() + arena_used_;
  for (int j = 0; j <= p.q; ++j)
    std::memcpy(to + static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_), p.zn[j],
                sizeof(double) * static_cast<std::size_t>(nx_));
  arena_used_ += need;
  last_serial_ = p.serial;
  // The next step's lines, for writing (see prefetch_next()), as many as this one took.
  const double* next = arena_.get() + arena_used_;
  for (std::size_t k2 = 0; k2 < need && arena_used_ + k2 < arena_size_; k2 += 8) prefetch_for_write(next + k2);
  return true;
}

void StateBlock::append_in_step(double t, long grid, RowKind kind, const int* modes, double seg_end) {
  if (n_ >= capacity_ || n_steps_ == 0)
    throw std::length_error("StateBlock::append_in_step on a full block or without a step");
  begin_row(t, grid, kind, modes, seg_end, static_cast<int>(n_steps_ - 1));
  prefetch_next();
}

const double* StateBlock::state(std::size_t i, double* scratch) const {
  const int k = step_of_[i];
  if (k < 0) return x(i);
  const std::size_t ks = static_cast<std::size_t>(k);
  const double* zn[NordsieckStep::kMaxVectors];
  for (int j = 0; j <= step_q_[ks]; ++j)
    zn[j] = arena_.get() + step_at_[ks] + static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_);
  nordsieck_value(step_tn_[ks], step_h_[ks], step_q_[ks], zn, nx_, t_[i], scratch);
  return scratch;
}

void StateBlock::prefetch_next() const {
  const std::size_t i = n_;
  if (i >= capacity_) return;
  // A line of each array is asked for once, when the next row is the first in it (8 rows
  // of doubles share a line, 64 of kinds), and the first row's lines in any case.
  const auto ask = [i](const auto* p) {
    if (i == 0 || (reinterpret_cast<std::uintptr_t>(p) & 63) < sizeof(*p)) prefetch_for_write(p);
  };
  ask(t_.get() + i);
  ask(grid_.get() + i);
  ask(seg_end_.get() + i);
  ask(step_of_.get() + i);
  ask(kind_.get() + i);
  if (nm_ > 0) {
    const int* m = modes_.get() + i * static_cast<std::size_t>(nm_);
    for (int k = 0; k < nm_; k += 16) prefetch_for_write(m + k);
    prefetch_for_write(m + nm_ - 1);
  }
}

// The next row's state, for a row that holds one (append()).
void StateBlock::prefetch_next_state() const {
  if (n_ >= capacity_ || nx_ == 0) return;
  const double* x = x_.get() + n_ * static_cast<std::size_t>(nx_);
  for (int k = 0; k < nx_; k += 8) prefetch_for_write(x + k);  // 8 doubles per 64-byte line
  prefetch_for_write(x + nx_ - 1);
}

bool StateBlock::eval_row(RunContext& ctx, std::size_t i, double* scratch) const {
  ctx.set_modes(modes(i));
  ctx.set_segment_end(segment_end(i));
  return ctx.eval_logged(t(i), state(i, scratch));
}

void StateBlock::evaluate(RunContext& ctx, int width) {
  if (!values_ || width_ != width) {
    values_ = std::make_unique_for_overwrite<double[]>(capacity_ * static_cast<std::size_t>(width));
    width_ = width;
  }
  const double seg_end = ctx.segment_end();
  std::copy(ctx.modes().begin(), ctx.modes().begin() + nm_, own_modes_.get());
  evaluated_ = true;
  for (n_evaluated_ = 0; n_evaluated_ < n_; ++n_evaluated_) {
    const std::size_t r = n_evaluated_;
    if (!eval_row(ctx, r, x_scratch_.get())) {
      fault_ = ctx.last_fault();
      break;
    }
    ctx.copy_logged(values_.get() + r * static_cast<std::size_t>(width));
  }
  ctx.set_modes(own_modes_.get());
  ctx.set_segment_end(seg_end);
}

void StateBlock::clear() {
  evaluated_ = false;
  n_evaluated_ = 0;
  fault_.clear();
  n_ = 0;
  n_steps_ = 0;
  arena_used_ = 0;
  last_serial_ = -1;
}

// Every member is movable: the default moves swap them all, and a member added later
// cannot be forgotten here.
void StateBlock::swap(StateBlock& o) noexcept { std::swap(*this, o); }
static_assert(std::is_nothrow_move_constructible_v<StateBlock> && std::is_nothrow_move_assignable_v<StateBlock>);

struct WriterThread::State {
  std::unique_ptr<RunContext> ctx;
  LogLayout layout;
  RowBlock rows;          // evaluated rows, written to the inner sink when full (or on a flush)
  std::vector<double> x;  // a row's state, interpolated in its step
  // Up to `buffers` blocks, made when the solver first needs one more (a block the writer
  // has not given back yet): when the writer keeps pace a run uses a few, and an unused
  // block costs no allocation (each page the first touch of a block faults in costs
  // microseconds on a virtual machine). Sized once: slots never move.
  std::vector<StateBlock> pool;
  std::size_t made = 0;
  // The blocks' shape, kept here: the solver's thread makes blocks and does not read the
  // writer's context for it.
  int nx = 0, nm = 0;
  std::deque<std::size_t> queue;
  std::vector<std::size_t> free;
  std::size_t in_flight = 0;
  std::size_t written = 0;
  std::exception_ptr error;
  bool closing = false;
  bool flush_requested = false;  // drain(): write the rows held once the queue is empty
  bool busy = false;             // evaluating or writing a block (not napping)
  std::chrono::steady_clock::time_point last_write = std::chrono::steady_clock::now();
  std::chrono::microseconds nap{250};
  std::mutex m;
  std::condition_variable cv;
  std::thread worker;

  // Hands the rows held to the inner sink (outside the lock: only this thread touches rows).
  std::size_t write_rows(ResultSink& inner) {
    const std::size_t n = rows.size();
    if (n > 0) inner.write(rows);
    rows.clear();
    last_write = std::chrono::steady_clock::now();
    return n;
  }

  void run(ResultSink& inner, const CompiledDiagram& diagram, std::size_t capacity) {
    try {
      // The writer's context and rows are allocated here, from this thread's own heap: made
      // on the solver's thread they came from the heap the solver's data lives in, and
      // shared cache lines, which the two CPUs then passed back and forth at every write.
      ctx = std::make_unique<RunContext>(diagram);
      rows = RowBlock(layout.width(), capacity);
      x.assign(static_cast<std::size_t>(nx), 0.0);
      inner.begin(layout);  // files are created here, off the solver's thread
    } catch (...) {
      std::lock_guard lock(m);
      error = std::current_exception();
    }
    for (;;) {
      std::size_t i = 0;
      bool have_block = false, failed, flush;
      {
        std::unique_lock lock(m);
        // The solver does not wake this thread for every block (a wake-up is a system call,
        // and on a virtual machine an interrupt to the other CPU, each costing the solver
        // microseconds): it looks for blocks itself, every `nap`, which doubles while it
        // finds none (up to 64 ms) and is back at 0.25 ms when it does.
        const auto ready = [&] { return closing || flush_requested || !queue.empty(); };
        if (!ready()) {
          if (!cv.wait_for(lock, nap, ready)) nap = std::min(nap * 2, std::chrono::microseconds(64000));
        }
        if (!ready()) continue;
        nap = std::chrono::microseconds(250);
        if (queue.empty() && closing && !flush_requested && rows.empty()) return;
        if (!queue.empty()) {
          i = queue.front();
          queue.pop_front();
          have_block = true;
        }
        busy = true;
        failed = static_cast<bool>(error);
        // Rows go to the file when the block fills, half a second after the last write (a
        // slow run's file stays current), and when the solver waits for them.
        flush = queue.empty() && (flush_requested || closing);
      }
      std::exception_ptr e;
      std::size_t n = 0;
      if (!failed) {
        try {
          if (have_block && pool[i].evaluated()) {  // evaluated on the solver's thread
            const StateBlock& b = pool[i];
            const std::size_t w = static_cast<std::size_t>(layout.width());
            for (std::size_t r = 0; r < b.evaluated_rows(); ++r) {
              std::copy(b.values(r), b.values(r) + w, rows.append(b.t(r), b.grid(r), b.kind(r)));
              if (rows.full()) n += write_rows(inner);
            }
            if (!b.fault().empty()) e = std::make_exception_ptr(SimulationError(b.fault()));
          } else if (have_block) {
            const StateBlock& b = pool[i];
            for (std::size_t r = 0; r < b.size(); ++r) {
              if (!b.eval_row(*ctx, r, x.data())) {
                e = std::make_exception_ptr(SimulationError(ctx->last_fault()));
                break;
              }
              ctx->copy_logged(rows.append(b.t(r), b.grid(r), b.kind(r)));
              if (rows.full()) n += write_rows(inner);
            }
          }
          if (e || flush || std::chrono::steady_clock::now() - last_write > std::chrono::milliseconds(500))
            n += write_rows(inner);
        } catch (...) {
          if (!e) e = std::current_exception();
        }
      }
      if (failed || e) rows.clear();
      {
        std::lock_guard lock(m);
        if (e && !error) error = e;
        written += n;
        if (have_block) {
          pool[i].clear();
          free.push_back(i);
          --in_flight;
        }
        if (flush && queue.empty()) flush_requested = false;
        busy = false;
      }
      cv.notify_all();
    }
  }
};

WriterThread::WriterThread(ResultSink& inner, ResultSink* progress, int buffers)
    : inner_(inner), progress_(progress), buffers_(std::max(2, buffers)), s_(std::make_unique<State>()) {}

WriterThread::~WriterThread() {
  if (s_->worker.joinable()) {
    {
      std::lock_guard lock(s_->m);
      s_->closing = true;
    }
    s_->cv.notify_all();
    s_->worker.join();
  }
}

StateBlock WriterThread::begin_states(const CompiledDiagram& diagram, const LogLayout& layout, std::size_t capacity) {
  State& s = *s_;
  s.layout = layout;
  s.nx = diagram.size();
  // As many modes as a run context holds (RunContext::modes(): at least one), which is
  // what the solver appends and the writer's set_modes() reads.
  s.nm = std::max(diagram.num_modes(), 1);
  s.pool.resize(static_cast<std::size_t>(buffers_));
  s.worker = std::thread([&s, &diagram, capacity, this] { s.run(inner_, diagram, capacity); });
  return StateBlock(s.nx, s.nm, kStateRows);
}

void WriterThread::write_states(StateBlock& states, RunContext* solver_ctx) {
  if (states.empty()) return;
  State& s = *s_;
  bool faulted = false;
  std::string fault;
  if (solver_ctx) {
    // Behind: evaluating, with blocks waiting. A writer that naps with blocks waiting is
    // woken instead (below): it is not slow, it has not looked yet.
    bool behind;
    {
      std::lock_guard lock(s.m);
      behind = share_after_ == 0 || (s.busy && s.queue.size() >= share_after_);
    }
    if (behind) {
      states.evaluate(*solver_ctx, s.layout.width());
      caller_rows_ += states.evaluated_rows();
      faulted = !states.fault().empty();
      if (faulted) fault = states.fault();
    }
  }
  {
    std::unique_lock lock(s.m);
    s.cv.wait(lock, [&] { return !s.free.empty() || s.made < s.pool.size(); });
    if (s.error) std::rethrow_exception(s.error);
    std::size_t i;
    if (!s.free.empty()) {
      i = s.free.back();  // the most recently freed: its pages are the warmest
      s.free.pop_back();
    } else {
      i = s.made++;
      s.pool[i] = StateBlock(s.nx, s.nm, kStateRows);
    }
    ++s.in_flight;
    // The caller's block and the free one trade places: same shape, nothing copied.
    s.pool[i].swap(states);
    s.queue.push_back(i);
    states.prefetch_next();
    // The writer finds the block on its own (see run()); it is woken only when it naps
    // with blocks waiting (or they pile up), so that the solver seldom evaluates or waits.
    if (!faulted && s.queue.size() < 2 && s.queue.size() < s.pool.size() / 2) return;
    if (!faulted && s.busy && s.queue.size() < s.pool.size() / 2) return;
  }
  s.cv.notify_all();
  if (!faulted) return;
  // The run ends here, as it would have evaluating inline: once the rows before the fault
  // are written (rows_written() counts them), the fault the writer now holds is thrown.
  std::unique_lock lock(s.m);
  s.cv.wait(lock, [&] { return s.in_flight == 0; });
  if (s.error) std::rethrow_exception(s.error);
  throw SimulationError(fault);
}

void WriterThread::drain() {
  State& s = *s_;
  std::unique_lock lock(s.m);
  s.flush_requested = true;
  s.cv.notify_all();
  s.cv.wait(lock, [&] { return s.in_flight == 0 && !s.flush_requested; });
  if (s.error) std::rethrow_exception(s.error);
}

std::size_t WriterThread::rows_written() const {
  std::lock_guard lock(s_->m);
  return s_->written;
}

void WriterThread::write(const RowBlock&) {
  throw OutputError("a WriterThread evaluates rows from states (simulate() hands them over); it takes no rows");
}

void WriterThread::progress(const RunProgress& p) {
  if (progress_) progress_->progress(p);
}

void WriterThread::finish(const SimulationResult& r) {
  State& s = *s_;
  if (s.worker.joinable()) {
    {
      std::lock_guard lock(s.m);
      s.closing = true;
    }
    s.cv.notify_all();
    s.worker.join();
  }
  inner_.finish(r);
  if (progress_) progress_->finish(r);
}

}  // namespace blocksim
