#include "framework/output/writer_thread.hpp"

#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>

#include "framework/diagnostics.hpp"
#include "framework/run_context.hpp"
#include "framework/simulator.hpp"

namespace blocksim {

StateBlock::StateBlock(int nx, int nmodes, std::size_t capacity) : nx_(nx), nm_(nmodes), capacity_(capacity) {
  t_.reserve(capacity);
  grid_.reserve(capacity);
  kind_.reserve(capacity);
  seg_end_.reserve(capacity);
  x_.reserve(capacity * static_cast<std::size_t>(nx));
  modes_.reserve(capacity * static_cast<std::size_t>(nmodes));
}

void StateBlock::append(double t, long grid, RowKind kind, const double* x, const int* modes, double seg_end) {
  t_.push_back(t);
  grid_.push_back(grid);
  kind_.push_back(kind);
  seg_end_.push_back(seg_end);
  x_.insert(x_.end(), x, x + nx_);
  modes_.insert(modes_.end(), modes, modes + nm_);
}

void StateBlock::clear() {
  t_.clear();
  grid_.clear();
  kind_.clear();
  seg_end_.clear();
  x_.clear();
  modes_.clear();
}

void StateBlock::copy_from(const StateBlock& o) {
  t_.assign(o.t_.begin(), o.t_.end());
  grid_.assign(o.grid_.begin(), o.grid_.end());
  kind_.assign(o.kind_.begin(), o.kind_.end());
  seg_end_.assign(o.seg_end_.begin(), o.seg_end_.end());
  x_.assign(o.x_.begin(), o.x_.end());
  modes_.assign(o.modes_.begin(), o.modes_.end());
}

struct WriterThread::State {
  std::unique_ptr<RunContext> ctx;
  LogLayout layout;
  RowBlock rows;
  std::vector<StateBlock> pool;
  std::deque<std::size_t> queue;
  std::vector<std::size_t> free;
  std::size_t in_flight = 0;
  std::size_t written = 0;
  std::exception_ptr error;
  bool closing = false;
  std::mutex m;
  std::condition_variable cv;
  std::thread worker;

  void run(ResultSink& inner) {
    try {
      inner.begin(layout);  // files are created here, off the solver's thread
    } catch (...) {
      std::lock_guard lock(m);
      error = std::current_exception();
    }
    for (;;) {
      std::size_t i;
      bool failed;
      {
        std::unique_lock lock(m);
        cv.wait(lock, [&] { return closing || !queue.empty(); });
        if (queue.empty()) return;
        i = queue.front();
        queue.pop_front();
        failed = static_cast<bool>(error);
      }
      std::exception_ptr e;
      std::size_t n = 0;
      if (!failed) {
        try {
          const StateBlock& b = pool[i];
          for (std::size_t r = 0; r < b.size(); ++r) {
            ctx->set_modes(b.modes(r));
            ctx->set_segment_end(b.segment_end(r));
            if (!ctx->eval_logged(b.t(r), b.x(r))) {
              e = std::make_exception_ptr(SimulationError(ctx->last_fault()));
              break;
            }
            ctx->copy_logged(rows.append(b.t(r), b.grid(r), b.kind(r)));
          }
          if (!rows.empty()) inner.write(rows);
          n = rows.size();
        } catch (...) {
          if (!e) e = std::current_exception();
        }
        rows.clear();
      }
      {
        std::lock_guard lock(m);
        if (e && !error) error = e;
        written += n;
        pool[i].clear();
        free.push_back(i);
        --in_flight;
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

void WriterThread::begin_states(const CompiledDiagram& diagram, const LogLayout& layout, std::size_t capacity) {
  State& s = *s_;
  s.ctx = std::make_unique<RunContext>(diagram);
  s.layout = layout;
  s.rows = RowBlock(layout.width(), capacity);
  const int nm = static_cast<int>(s.ctx->modes().size());
  for (int k = 0; k < buffers_; ++k) {
    s.pool.emplace_back(diagram.size(), nm, capacity);
    s.free.push_back(static_cast<std::size_t>(k));
  }
  s.worker = std::thread([&s, this] { s.run(inner_); });
}

void WriterThread::write_states(const StateBlock& states) {
  if (states.empty()) return;
  State& s = *s_;
  std::size_t i;
  {
    std::unique_lock lock(s.m);
    s.cv.wait(lock, [&] { return !s.free.empty(); });
    if (s.error) std::rethrow_exception(s.error);
    i = s.free.back();
    s.free.pop_back();
    ++s.in_flight;
  }
  s.pool[i].copy_from(states);
  {
    std::lock_guard lock(s.m);
    s.queue.push_back(i);
  }
  s.cv.notify_all();
}

void WriterThread::drain() {
  State& s = *s_;
  std::unique_lock lock(s.m);
  s.cv.wait(lock, [&] { return s.in_flight == 0; });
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
