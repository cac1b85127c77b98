#include "framework/solve/simulator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include "framework/core/diagnostics.hpp"
#include "framework/solve/discrete_block.hpp"
#include "framework/solve/output_grid.hpp"
#include "framework/solve/writer_thread.hpp"
#include "framework/core/params.hpp"

namespace blocksim {

int SimulationResult::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  return -1;
}

std::size_t rows_per_block(int width) {
  const std::size_t bytes = 256 * 1024;
  return std::max<std::size_t>(16, bytes / (sizeof(double) * (static_cast<std::size_t>(width) + 2)));
}

namespace {

using Clock = std::chrono::steady_clock;

// Evaluates the logged signals at output times and events, and hands them to the sink in
// blocks: a block goes when it is full, or when half a second passed since the last one
// (so the files of a slow run stay current).
class Recorder {
 public:
  Recorder(RunContext& d, SimulationResult& r, ResultSink& sink, const LogLayout& layout, const SimulationSettings& s,
           Clock::time_point wall0)
      : d_(d),
        r_(r),
        sink_(sink),
        layout_(layout),
        writer_(sink.as_writer_thread()),
        limit_(s.state_limit),
        wall0_(wall0),
        last_handoff_(wall0),
        last_progress_(wall0) {
    const std::size_t cap = rows_per_block(layout.width());
    if (writer_) {  // the writer thread evaluates the rows from their states
      states_ = writer_->begin_states(d.diagram(), layout, cap);
      // ... but not a diagram whose outputs read a history (a transport delay's): the
      // solver's context holds it, so the rows are evaluated there, each as it comes.
      if (eager_) writer_->set_share_after(0);
    } else {
      block_ = RowBlock(layout.width(), cap);
      sink.begin(layout);
    }
    progress_.t_start = s.t_start;
    progress_.t_final = s.t_final;
    if (s.solver.is_fixed_step())
      hint_ = "; with " + s.solver.method + " at dt = " + fmt_number(s.solver.dt) +
              " this is typically a step beyond the method's stability limit (see `blocksim stiffness`)";
  }
  void set_integrator(Integrator* integ) {
    integ_ = integ;
    in_step_ = writer_ && integ && integ->has_nordsieck() && !eager_;
  }
  // Whether sample rows go to the writer as their step's polynomial (record_in_step).
  bool records_in_step() const { return in_step_; }

  // A sample row at t inside the integrator's last step (Integrator::step_past), for the
  // writer to interpolate there: the step's polynomial goes to the writer once, with the
  // rows in it. Returns false, recording nothing, when a row in the step could be beyond
  // state_limit (or not finite): the caller interpolates it and calls record(), which
  // finds the state and says so, at the row it does today.
  bool record_in_step(double t, long grid) {
    const NordsieckStep& p = integ_->nordsieck();
    if (p.serial != checked_serial_) {
      checked_serial_ = p.serial;
      checked_ok_ = p.bounded_by(limit_);
    }
    if (!checked_ok_ || !(std::abs(p.s(t)) <= 1.0 + 1e-9)) return false;
    if ((++calls_ & 7) == 0) now_ = Clock::now();
    const auto now = now_;
    if (now - last_progress_ > std::chrono::milliseconds(100)) report_progress(t, now);
    if (!layout_.any_due(grid)) return true;
    if (states_.last_step_serial() != p.serial && !states_.add_step(p)) {
      hand_off(now);
      if (!states_.add_step(p)) return false;  // a step larger than a block holds
    }
    ++r_.row_count;
    states_.append_in_step(t, grid, RowKind::sample, d_.modes().data(), d_.segment_end());
    if (states_.full() || now - last_handoff_ > std::chrono::milliseconds(500)) hand_off(now);
    return true;
  }

  // Evaluates every output at (t, x) and appends a row (when a signal is due); stops a
  // diverging run. grid: the output-grid index of a sample, -1 for event and final rows.
  void record(double t, const Eigen::VectorXd& x, long grid, RowKind kind) {
    // One vectorised test per row (false for NaN too); the loop only finds which state.
    if (!(x.array().abs() <= limit_).all())
      for (Eigen::Index i = 0; i < x.size(); ++i)
        if (!(std::abs(x[i]) <= limit_))
          throw SimulationError("the solution diverges: " + d_.describe_state(static_cast<int>(i)) + " = " +
                                fmt_number(x[i]) + " at t = " + fmt_number(t) + " is beyond state_limit = " +
                                fmt_number(limit_) + hint_ + " (raise --state-limit if such values are expected)");
    // The clock is read every 8th call (it costs as much as interpolating the state).
    if ((++calls_ & 7) == 0) now_ = Clock::now();
    const auto now = now_;
    if (now - last_progress_ > std::chrono::milliseconds(100)) report_progress(t, now);
    if (kind == RowKind::sample && !layout_.any_due(grid)) return;
    ++r_.row_count;  // a row the writer thread cannot evaluate is uncounted by drain()
    if (writer_) {
      states_.append(t, grid, kind, x.data(), d_.modes().data(), d_.segment_end());
      if (eager_ || states_.full() || now - last_handoff_ > std::chrono::milliseconds(500)) hand_off(now);
      return;
    }
    if (!d_.eval_logged(t, x.data())) {
      --r_.row_count;
      throw SimulationError(d_.last_fault());
    }
    d_.copy_logged(block_.append(t, grid, kind));
    if (block_.full() || now - last_handoff_ > std::chrono::milliseconds(500)) hand_off(now);
  }
  // Hands the rows held to the sink.
  void hand_off(Clock::time_point now = Clock::now()) {
    last_handoff_ = now;
    if (writer_) {
      if (states_.empty()) return;
      try {
        writer_->write_states(states_, &d_);  // throws a fault the writer found in an earlier block
      } catch (...) {
        states_.clear();  // rows after the fault: not results
        r_.row_count = writer_->rows_written();
        throw;
      }
      return;
    }
    if (block_.empty()) return;
    sink_.write(block_);
    block_.clear();
  }
  // With a writer thread: waits for it, and counts the rows it wrote (a non-finite output
  // it found ends the rows there, and drain() throws it).
  void drain() {
    if (!writer_) return;
    try {
      writer_->drain();
    } catch (...) {
      r_.row_count = writer_->rows_written();
      throw;
    }
    r_.row_count = writer_->rows_written();
  }
  void report_progress(double t, Clock::time_point now) {
    last_progress_ = now;
    progress_.t = t;
    progress_.steps = integ_ ? integ_->stats().steps : 0;
    progress_.events = r_.time_events + r_.state_events;
    progress_.wall = std::chrono::duration<double>(now - wall0_).count();
    sink_.progress(progress_);
  }

 private:
  RunContext& d_;
  SimulationResult& r_;
  ResultSink& sink_;
  const LogLayout& layout_;
  const bool eager_ = !d_.diagram().history_blocks().empty();
  WriterThread* writer_;
  RowBlock block_;
  StateBlock states_;
  double limit_;
  std::string hint_;
  Integrator* integ_ = nullptr;
  bool in_step_ = false;
  long checked_serial_ = -1;  // the last step whose polynomial was checked against limit_
  bool checked_ok_ = false;
  Clock::time_point wall0_, last_handoff_, last_progress_, now_ = Clock::now();
  unsigned calls_ = 0;
  RunProgress progress_;
};

}  // namespace

namespace {
// The outcome of a run with the rows a MemorySink kept.
SimulationResult with_rows(SimulationResult out, SimulationResult& rows) {
  if (!rows.columns.empty() || out.columns.empty()) out.columns = std::move(rows.columns);
  out.times = std::move(rows.times);
  out.kinds = std::move(rows.kinds);
  out.values = std::move(rows.values);
  return out;
}
}  // namespace

SimulationResult simulate(const CompiledDiagram& diagram, const SimulationSettings& settings, StopToken stop) {
  SimulationResult rows;
  MemorySink memory(rows);
  return with_rows(simulate(diagram, settings, memory, stop), rows);
}

SimulationResult simulate(RunContext& ctx, const SimulationSettings& settings, StopToken stop) {
  SimulationResult rows;
  MemorySink memory(rows);
  return with_rows(simulate(ctx, settings, memory, stop), rows);
}

SimulationResult simulate(const CompiledDiagram& diagram, const SimulationSettings& settings, ResultSink& sink,
                          StopToken stop) {
  std::unique_ptr<RunContext> ctx;
  try {
    ctx = std::make_unique<RunContext>(diagram);
  } catch (const std::bad_alloc&) {
    SimulationResult r;
    r.columns = diagram.logged_columns();
    r.t_reached = settings.t_start;
    r.failure = "out of memory while setting up the run";
    try {
      sink.finish(r);
    } catch (...) {
    }
    return r;
  }
  return simulate(*ctx, settings, sink, stop);
}

void check_state_tolerances(const SimulationSettings& s, const CompiledDiagram& d, Diagnostics& diags) {
  for (const auto& [block, tol] : s.state_atol) {
    const std::string at = "/simulation/state_atol/" + block;
    const int b = d.find_block(block);
    if (b < 0) {
      diags.error(at, "no block \"" + block + "\" in the diagram");
      continue;
    }
    const int n = d.block(b).num_states();
    if (n == 0)
      diags.error(at, "block \"" + block + "\" has no states");
    else if (tol.size() != 1 && static_cast<int>(tol.size()) != n)
      diags.error(at, std::to_string(tol.size()) + " tolerances for block \"" + block + "\", which has " +
                          std::to_string(n) + " states (give one, or one per state)");
  }
}

std::string fixed_step_sample_time_problem(const SimulationSettings& s, const CompiledDiagram& d) {
  if (!s.solver.is_fixed_step()) return {};
  const double dt = s.solver.dt;
  auto multiple = [dt](double v) {
    const double r = v / dt, k = std::round(r);
    return std::abs(r - k) <= 1e-9 * std::max(1.0, r);
  };
  for (int b = 0; b < d.num_blocks(); ++b) {
    const auto* disc = dynamic_cast<const DiscreteBlock*>(&d.block(b));
    if (!disc) continue;
    const SampleTime& st = disc->sample_time();
    if (multiple(st.period) && st.period >= dt * (1 - 1e-9) && multiple(st.offset - s.t_start)) continue;
    return "dt = " + fmt_number(dt) + " of the fixed-step " + s.solver.method +
           " solver does not divide the sample time " + st.describe() + " of block \"" + d.block_name(b) +
           "\" (from t_start = " + fmt_number(s.t_start) +
           "): fixed-step solvers step on every sample hit; choose dt = Ts / m";
  }
  return {};
}

std::vector<double> state_tolerances(const SimulationSettings& s, const CompiledDiagram& d) {
  std::vector<double> out(static_cast<std::size_t>(d.size()), s.solver.atol);
  for (const auto& [block, tol] : s.state_atol) {
    const int b = d.find_block(block);
    if (b < 0) throw SimulationError("state_atol names no block \"" + block + "\"");
    const int n = d.block(b).num_states(), off = d.state_offset(b);
    if (tol.size() != 1 && static_cast<int>(tol.size()) != n)
      throw SimulationError("state_atol of block \"" + block + "\" has " + std::to_string(tol.size()) + " values for " +
                            std::to_string(n) + " states");
    for (int i = 0; i < n; ++i)
      out[static_cast<std::size_t>(off + i)] = tol.size() == 1 ? tol[0] : tol[static_cast<std::size_t>(i)];
  }
  return out;
}

namespace {

// One run of simulate(), in the phases of Drake's Simulator: initialize (the integrator,
// the initial row), then advance through the segments between breakpoints (time events
// and sample hits), the output rows and state events inside each; then the rows still held
// go to the sink, also after a failure, and the statistics are collected.
class RunLoop {
 public:
  RunLoop(RunContext& ctx, const SimulationSettings& settings, ResultSink& sink, StopToken stop)
      : ctx_(ctx),
        diagram_(ctx.diagram()),
        settings_(settings),
        sink_(sink),
        stop_(stop),
        t0_(settings.t_start),
        tf_(settings.t_final),
        h_(settings.effective_output_interval()),
        grid_(t0_, h_),
        listed_(settings.output_times),
        listed_from_(static_cast<std::size_t>(std::upper_bound(listed_.begin(), listed_.end(), t0_) - listed_.begin())),
        layout_(LogLayout::of(diagram_)),
        x_(diagram_.size()),
        recent_(static_cast<std::size_t>(settings.zeno_events), -1e300),
        t_(t0_),
        seg_end_(t0_) {
    r_.columns = diagram_.logged_columns();
  }

  SimulationResult run();

 private:
  // Grid row k: on the uniform grid, or at the listed times (entries at t0 are the initial row).
  double grid_at(long k) const {
    return listed_.empty() ? grid_.at(k) : listed_[listed_from_ + static_cast<std::size_t>(k - 1)];
  }
  // Grid points this close to a segment end merge with it (listed times: a few ulps).
  double merge_at(double end) const { return listed_.empty() ? 1e-9 * h_ : 1e-14 * std::max(1.0, std::abs(end)); }
  // Makes the integrator and the tables the segments use.
  void initialize();
  // Integrates segment s (up to breakpoint s, or t_final), with its rows, and takes the
  // breakpoint at its end.
  void advance_segment(std::size_t s);
  // The breakpoint at the end of segment s: a sample hit (which may need no restart) or a
  // time event (the rows before and after the jump).
  void take_breakpoint(std::size_t s, long k_here, bool hit);
  // A state event at te: the row before, new modes (and state resets), the row after.
  void handle_event(double te);
  // Steps until tout is in the last step, handling the events before it; false when an
  // event came first, after which the integrator has restarted and advance_to() goes on.
  bool step_past(double tout);
  // Advances to tout, handling the events before it; false when an event ended the
  // segment before tout (a transport delay's breakpoint came first).
  bool advance_to(double tout);
  // The history blocks record (t, x) (Block::record_history); a block whose input jumped
  // at t makes t + its delay a breakpoint (the jump reappears there), and at the start
  // t0 + k delay, k = 1, 2, 3 (the output leaves its initial value, then the kinks that
  // follow; later ones are smooth enough for the solver to step across).
  void history_point(double t, bool start = false);
  // Adds a breakpoint at tb to those from segment `from` on (merged with one there).
  void add_breakpoint(double tb, std::size_t from);
  // A failed run keeps what it computed: the rows still held go to the sink.
  void keep_rows_after_failure();
  void collect_stats();

  RunContext& ctx_;
  const CompiledDiagram& diagram_;
  const SimulationSettings& settings_;
  ResultSink& sink_;
  const StopToken stop_;
  const double t0_, tf_, h_;
  const OutputGrid grid_;
  const std::vector<double>& listed_;
  const std::size_t listed_from_;
  const LogLayout layout_;
  SimulationResult r_;
  Eigen::VectorXd x_;
  std::unique_ptr<Integrator> integ_;
  Clock::time_point wall0_;
  // The last zeno_events event times, for the Zeno guard.
  std::vector<double> recent_;
  std::size_t recent_at_ = 0;
  double t_, seg_end_;
  bool sink_failed_ = false;
  std::optional<Recorder> rec_;
  std::vector<double> bps_;
  std::vector<char> sample_only_;
  long n_grid_ = 0;
  long k_ = 1;  // next grid index
  double seg_start_ = 0;
  std::size_t seg_ = 0;       // the segment being integrated
  std::vector<char> jumped_;  // per history block: its input jumped at the last point
  // A sample hit that changes no state and no mode of the continuous part (the hit
  // indices discrete blocks keep as modes aside) needs no restart: the integrator goes on.
  std::vector<char> hit_tag_;
  Eigen::VectorXd x_before_;
  std::vector<int> modes_before_;
  bool go_on_ = false;
  double grid_origin_ = 0.0;  // of the fixed-step methods' steps (the settings' copy is initialize()'s)
  bool open_end_ = false;     // no breakpoint at t_final

  // The segment end the blocks see: at a breakpoint they read its left limit there; the run
  // ends at t_final without one when none is there, as a run that goes on passes it.
  double blocks_end(double end) const {
    return end == tf_ && open_end_ ? std::numeric_limits<double>::infinity() : end;
  }
};

SimulationResult RunLoop::run() {
  diagram_.initial_state(x_);
  ctx_.reset();
  if (const auto& start = settings_.start) {
    // A saved state made for this diagram (read_saved_state checked the sizes).
    if (start->x.size() != x_.size() || static_cast<int>(start->modes.size()) != diagram_.num_modes())
      throw std::logic_error("simulate: the start state is not this diagram's");
    x_ = start->x;
    ctx_.set_modes(start->modes.data());
  }
  ctx_.set_stop_token(stop_);
  wall0_ = Clock::now();
  try {
    initialize();
    for (std::size_t s = 0; s <= bps_.size(); ++s) advance_segment(s);
    rec_->hand_off();
    rec_->drain();
    r_.complete = true;
  } catch (const SimulationError& e) {
    r_.failure = e.what();
    if (integ_) t_ = std::max(t_, integ_->current_time());
    // The right-hand side refuses to go on once a stop is requested; say so plainly.
    if (stop_.stop_requested()) r_.failure = "interrupted by a signal at t = " + fmt_number(t_);
  } catch (const OutputError& e) {
    sink_failed_ = true;
    r_.failure = std::string("cannot write results: ") + e.what();
  } catch (const std::bad_alloc&) {
    r_.failure = "out of memory at t = " + fmt_number(t_) + " (" + std::to_string(r_.rows()) + " rows recorded)";
  } catch (const std::exception& e) {
    r_.failure = std::string("internal error: ") + e.what();
  } catch (...) {  // a plugin block may throw anything
    r_.failure = "a block threw a non-standard exception at t = " + fmt_number(t_);
  }
  if (!r_.complete && !sink_failed_ && rec_) keep_rows_after_failure();
  collect_stats();
  try {
    sink_.finish(r_);
  } catch (const std::exception& e) {
    if (r_.complete)
      r_.failure = std::string("cannot write results: ") + e.what();
    else if (!sink_failed_)
      r_.failure += std::string("; cannot write results: ") + e.what();
    r_.complete = false;
  }
  return r_;
}

void RunLoop::initialize() {
  bps_ = diagram_.breakpoints(t0_, tf_, &sample_only_);
  n_grid_ = listed_.empty() ? static_cast<long>(std::floor((tf_ - t0_) / h_ + 1e-9))
                            : static_cast<long>(listed_.size() - listed_from_);
  Recorder& rec = rec_.emplace(ctx_, r_, sink_, layout_, settings_, wall0_);
  if (const std::string why = fixed_step_sample_time_problem(settings_, diagram_); !why.empty())
    throw SimulationError(why);
  SolverSettings solver = settings_.solver;
  solver.max_steps = settings_.effective_max_steps();
  if (const double d = diagram_.min_history_delay(); d > 0) {
    // Steps of at most the shortest delay: t - delay is then in the past the blocks have
    // recorded, at every point a step evaluates.
    if (solver.is_fixed_step() && solver.dt > d * (1 + 1e-12))
      throw SimulationError(
          "dt = " + fmt_number(solver.dt) + " of the fixed-step " + solver.method +
          " solver is longer than the shortest delay (a transport delay or a variable delay's min_delay), " +
          fmt_number(d) + " s: a step reads its inputs' past within one delay; choose dt <= " + fmt_number(d));
    if (!solver.is_fixed_step()) solver.max_step = solver.max_step > 0 ? std::min(solver.max_step, d) : d;
  }
  if (!settings_.state_atol.empty()) solver.atol_per_state = state_tolerances(settings_, diagram_);
  // A run from a saved state at its time goes on on its fixed steps' grid (with the same dt),
  // where the run it continues steps.
  const SavedState* start = settings_.start.get();
  if (std::isnan(solver.grid_origin))
    solver.grid_origin = start && start->t == t0_ && start->grid_dt == solver.dt && std::isfinite(start->grid_origin)
                             ? start->grid_origin
                             : t0_;
  solver.run_end = tf_;
  if (settings_.start && solver.is_fixed_step()) solver.resume_on_grid = !diagram_.breakpoint_at(t0_);
  open_end_ = !diagram_.breakpoint_at(tf_);
  grid_origin_ = solver.grid_origin;
  integ_ = make_integrator(solver, ctx_);
  rec.set_integrator(integ_.get());
  seg_start_ = t0_;
  hit_tag_.assign(static_cast<std::size_t>(diagram_.num_modes()), 0);
  for (int b = 0; b < diagram_.num_blocks(); ++b)
    if (dynamic_cast<const DiscreteBlock*>(&diagram_.block(b)))
      hit_tag_[static_cast<std::size_t>(diagram_.mode_offset(b))] = 1;
  x_before_.resize(x_.size());
  modes_before_.resize(hit_tag_.size());
}

void RunLoop::advance_segment(std::size_t s) {
  Recorder& rec = *rec_;
  seg_ = s;
  if (s == 0) {
    ctx_.set_segment_end(blocks_end(s < bps_.size() ? bps_[s] : tf_));
    ctx_.update_modes(t0_, x_, nullptr);
    history_point(t0_, true);
  }
  seg_end_ = s < bps_.size() ? bps_[s] : tf_;
  ctx_.set_segment_end(blocks_end(seg_end_));
  if (s == 0) rec.record(t0_, x_, 0, RowKind::sample);
  if (go_on_)
    integ_->extend(seg_end_);
  else
    integ_->start(seg_start_, x_, seg_end_);
  go_on_ = false;
  for (; k_ <= n_grid_; ++k_) {
    const double g = grid_at(k_);
    if (g >= seg_end_ - merge_at(seg_end_)) break;
    // With a writer and CVODE the writer interpolates the row from its step (the
    // solver's thread only steps); else, or after an event or for a step that could
    // pass state_limit, the row is interpolated here.
    if (rec.records_in_step() && step_past(g) && rec.record_in_step(g, k_)) {
      t_ = g;
    } else {
      if (!advance_to(g)) break;  // the segment now ends before g
      rec.record(g, x_, k_, RowKind::sample);
    }
    if (stop_.stop_requested()) throw SimulationError("interrupted by a signal at t = " + fmt_number(g));
  }
  advance_to(seg_end_);
  // A sample hit (and nothing else) is no event for the rows: held outputs change there
  // as the output grid shows them, the value after the hit at a grid point on it.
  const bool hit = s < bps_.size() && sample_only_[s];
  const bool on_grid = k_ <= n_grid_ && std::abs(grid_at(k_) - seg_end_) <= merge_at(seg_end_);
  // A sample hit at t_final is taken, as any other: the last row shows its outputs.
  if (s == bps_.size() && diagram_.sample_hit_at(tf_)) ctx_.update_modes(tf_, x_, nullptr);
  // The left limit at a breakpoint, or t_final.
  if (!hit) rec.record(seg_end_, x_, -1, s < bps_.size() ? RowKind::before_event : RowKind::sample);
  const long k_here = on_grid ? k_++ : -1;
  if (s < bps_.size()) take_breakpoint(s, k_here, hit);
  seg_start_ = seg_end_;
}

void RunLoop::take_breakpoint(std::size_t s, long k_here, bool hit) {
  Recorder& rec = *rec_;
  ctx_.set_segment_end(blocks_end(s + 1 < bps_.size() ? bps_[s + 1] : tf_));
  if (hit) {
    x_before_ = x_;
    std::copy(ctx_.modes().begin(), ctx_.modes().end(), modes_before_.begin());
  }
  ctx_.update_modes(seg_end_, x_, nullptr);
  history_point(seg_end_);  // the value after the jump (the step ending here gave the one before)
  if (hit) {
    go_on_ = (x_.array() == x_before_.array()).all();
    for (std::size_t m = 0; go_on_ && m < hit_tag_.size(); ++m)
      go_on_ = hit_tag_[m] || ctx_.modes()[m] == modes_before_[m];
    if (k_here >= 0) rec.record(grid_at(k_here), x_, k_here, RowKind::sample);
    ++r_.sample_hits;
  } else {
    rec.record(seg_end_, x_, -1, RowKind::after_event);  // the value after the jump
    ++r_.time_events;
  }
}

void RunLoop::handle_event(double te) {
  t_ = te;
  rec_->record(te, x_, -1, RowKind::before_event);
  if (!diagram_.history_blocks().empty()) ctx_.record_history(te, x_.data());
  ctx_.update_modes(te, x_, integ_->root_directions().data());
  history_point(te);
  rec_->record(te, x_, -1, RowKind::after_event);
  ++r_.state_events;
  const double oldest = recent_[recent_at_];
  recent_[recent_at_] = te;
  recent_at_ = (recent_at_ + 1) % recent_.size();
  if (te - oldest < settings_.zeno_window) {
    std::string who;
    long most = 0;
    for (const auto& e : ctx_.event_counts())
      if (e.count > most) most = e.count, who = "block \"" + e.block + "\" (zero crossing " + e.kind + ")";
    throw SimulationError("Zeno behaviour: " + std::to_string(settings_.zeno_events) + " events within " +
                          fmt_number(te - oldest) + " s before t = " + fmt_number(te) + ", most from " + who +
                          ". Try a smooth model of the discontinuity, or raise zeno_events / zeno_window");
  }
  integ_->start(te, x_, seg_end_);
}

bool RunLoop::step_past(double tout) {
  const AdvanceResult res = integ_->step_past(tout, x_);
  if (!res.root) return true;
  handle_event(res.t);
  return false;
}

bool RunLoop::advance_to(double tout) {
  for (;;) {
    const double target = std::min(tout, seg_end_);
    const AdvanceResult res = integ_->advance(target, x_);
    if (!res.root) {
      t_ = target;
      return target == tout;
    }
    handle_event(res.t);
  }
}

void RunLoop::history_point(double t, bool start) {
  const auto& blocks = diagram_.history_blocks();
  if (blocks.empty()) return;
  jumped_.resize(blocks.size());  // once: the number of history blocks is fixed
  ctx_.record_history(t, x_.data(), jumped_.data());
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const double d = diagram_.block(blocks[i]).history_delay();
    if (d <= 0) continue;  // a variable delay: no breakpoints of its own
    if (start)
      for (int k = 1; k <= 3; ++k) add_breakpoint(t + k * d, seg_);
    else if (jumped_[i])
      add_breakpoint(t + d, seg_);
  }
}

void RunLoop::add_breakpoint(double tb, std::size_t from) {
  if (!(tb < tf_ - merge_at(tf_))) return;
  const double tol = CompiledDiagram::breakpoint_tolerance(tb);
  const auto it = std::lower_bound(bps_.begin() + static_cast<std::ptrdiff_t>(from), bps_.end(), tb - tol);
  const auto i = static_cast<std::size_t>(it - bps_.begin());
  if (i < bps_.size() && bps_[i] <= tb + tol) {
    sample_only_[i] = 0;  // a jump there too: rows before and after it, a restart
    return;
  }
  bps_.insert(it, tb);
  sample_only_.insert(sample_only_.begin() + static_cast<std::ptrdiff_t>(i), 0);
  if (i == seg_ && tb < seg_end_) {  // inside the segment being integrated: it ends there now
    seg_end_ = tb;
    ctx_.set_segment_end(tb);
  }
}

void RunLoop::keep_rows_after_failure() {
  try {
    rec_->hand_off();
    rec_->drain();
  } catch (const SimulationError& e) {
    // The writer thread found a non-finite output in a row before the failure: that
    // came first.
    r_.failure = e.what();
  } catch (const std::exception& e) {
    sink_failed_ = true;
    r_.failure += std::string("; cannot write results: ") + e.what();
  }
}

void RunLoop::collect_stats() {
  r_.wall_time = std::chrono::duration<double>(Clock::now() - wall0_).count();
  r_.t_reached = r_.complete ? tf_ : t_;
  if (integ_) r_.stats = integ_->stats();
  r_.stats.jacobian_block_evals = ctx_.jacobian_block_evals();
  r_.rhs_evals = ctx_.rhs_evals();
  r_.events = ctx_.event_counts();
  ctx_.set_stop_token({});
  r_.x_final = x_;
  r_.modes_final = ctx_.modes();
  r_.final_state = saved_state_json(diagram_, r_.t_reached, x_, r_.modes_final, r_.complete);
  if (settings_.solver.is_fixed_step())  // where a continued run's steps go on
    r_.final_state["step_grid"] = {{"origin", grid_origin_}, {"dt", settings_.solver.dt}};
}

}  // namespace

SimulationResult simulate(RunContext& ctx, const SimulationSettings& settings, ResultSink& sink, StopToken stop) {
  return RunLoop(ctx, settings, sink, stop).run();
}

}  // namespace blocksim
