#include "framework/solve/simulator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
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
  Recorder(RunContext& d, SimulationResult& r, ResultSink& sink, const LogLayout& layout,
           const SimulationSettings& s, Clock::time_point wall0)
      : d_(d), r_(r), sink_(sink), layout_(layout), writer_(sink.as_writer_thread()),
        limit_(s.state_limit), wall0_(wall0), last_handoff_(wall0), last_progress_(wall0) {
    const std::size_t cap = rows_per_block(layout.width());
    if (writer_) {  // the writer thread evaluates the rows from their states
      states_ = writer_->begin_states(d.diagram(), layout, cap);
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
    in_step_ = writer_ && integ && integ->has_nordsieck();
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
          throw SimulationError("the solution diverges: " + d_.describe_state(static_cast<int>(i)) +
                                " = " + fmt_number(x[i]) + " at t = " + fmt_number(t) +
                                " is beyond state_limit = " + fmt_number(limit_) + hint_ +
                                " (raise --state-limit if such values are expected)");
    // The clock is read every 8th call (it costs as much as interpolating the state).
    if ((++calls_ & 7) == 0) now_ = Clock::now();
    const auto now = now_;
    if (now - last_progress_ > std::chrono::milliseconds(100)) report_progress(t, now);
    if (kind == RowKind::sample && !layout_.any_due(grid)) return;
    ++r_.row_count;  // a row the writer thread cannot evaluate is uncounted by drain()
    if (writer_) {
      states_.append(t, grid, kind, x.data(), d_.modes().data(), d_.segment_end());
      if (states_.full() || now - last_handoff_ > std::chrono::milliseconds(500)) hand_off(now);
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
    if (n == 0) diags.error(at, "block \"" + block + "\" has no states");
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
    return "dt = " + fmt_number(dt) + " of the fixed-step " + s.solver.method + " solver does not divide the sample time " +
           st.describe() + " of block \"" + d.block_name(b) + "\" (from t_start = " + fmt_number(s.t_start) +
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
    for (int i = 0; i < n; ++i) out[static_cast<std::size_t>(off + i)] = tol.size() == 1 ? tol[0] : tol[static_cast<std::size_t>(i)];
  }
  return out;
}

SimulationResult simulate(RunContext& ctx, const SimulationSettings& settings, ResultSink& sink, StopToken stop) {
  const CompiledDiagram& diagram = ctx.diagram();
  SimulationResult r;
  r.columns = diagram.logged_columns();
  const double t0 = settings.t_start, tf = settings.t_final;
  const double h = settings.effective_output_interval();
  const OutputGrid grid(t0, h);
  // Rows on the uniform grid, or at the listed times (entries at t0 are the initial row).
  const std::vector<double>& listed = settings.output_times;
  const std::size_t listed_from = static_cast<std::size_t>(
      std::upper_bound(listed.begin(), listed.end(), t0) - listed.begin());
  auto grid_at = [&](long k) {
    return listed.empty() ? grid.at(k) : listed[listed_from + static_cast<std::size_t>(k - 1)];
  };
  const LogLayout layout = LogLayout::of(diagram);

  Eigen::VectorXd x(diagram.size());
  diagram.initial_state(x);
  ctx.reset();
  ctx.set_stop_token(stop);
  std::unique_ptr<Integrator> integ;
  const auto wall0 = Clock::now();
  double t = t0;
  bool sink_failed = false;
  // Grid points this close to a segment end merge with it (listed times: a few ulps).
  auto merge_at = [&](double end) { return listed.empty() ? 1e-9 * h : 1e-14 * std::max(1.0, std::abs(end)); };
  // The last zeno_events event times, for the Zeno guard.
  std::vector<double> recent(static_cast<std::size_t>(settings.zeno_events), -1e300);
  std::size_t recent_at = 0;
  double seg_end = t0;
  std::optional<Recorder> rec_storage;

  try {
    std::vector<char> sample_only;
    const std::vector<double> bps = diagram.breakpoints(t0, tf, &sample_only);
    const auto n_grid = listed.empty() ? static_cast<long>(std::floor((tf - t0) / h + 1e-9))
                                       : static_cast<long>(listed.size() - listed_from);
    Recorder& rec = rec_storage.emplace(ctx, r, sink, layout, settings, wall0);

    // A state event at te: the row before, new modes (and state resets), the row after.
    auto handle_event = [&](double te) {
      t = te;
      rec.record(te, x, -1, RowKind::before_event);
      ctx.update_modes(te, x, integ->root_directions().data());
      rec.record(te, x, -1, RowKind::after_event);
      ++r.state_events;
      const double oldest = recent[recent_at];
      recent[recent_at] = te;
      recent_at = (recent_at + 1) % recent.size();
      if (te - oldest < settings.zeno_window) {
        std::string who;
        long most = 0;
        for (const auto& e : ctx.event_counts())
          if (e.count > most) most = e.count, who = "block \"" + e.block + "\" (zero crossing " + e.kind + ")";
        throw SimulationError("Zeno behaviour: " + std::to_string(settings.zeno_events) + " events within " +
                              fmt_number(te - oldest) + " s before t = " + fmt_number(te) + ", most from " + who +
                              ". Try a smooth model of the discontinuity, or raise zeno_events / zeno_window");
      }
      integ->start(te, x, seg_end);
    };
    // Steps until tout is in the last step, handling the events before it; false when an
    // event came first, after which the integrator has restarted and advance_to() goes on.
    auto step_past = [&](double tout) {
      const AdvanceResult res = integ->step_past(tout, x);
      if (!res.root) return true;
      handle_event(res.t);
      return false;
    };
    auto advance_to = [&](double tout) {
      for (;;) {
        const AdvanceResult res = integ->advance(tout, x);
        if (!res.root) break;
        handle_event(res.t);
      }
      t = tout;
    };

    if (const std::string why = fixed_step_sample_time_problem(settings, diagram); !why.empty())
      throw SimulationError(why);
    SolverSettings solver = settings.solver;
    solver.max_steps = settings.effective_max_steps();
    if (!settings.state_atol.empty()) solver.atol_per_state = state_tolerances(settings, diagram);
    integ = make_integrator(solver, ctx);
    rec.set_integrator(integ.get());
    long k = 1;  // next grid index
    double seg_start = t0;
    // A sample hit that changes no state and no mode of the continuous part (the hit
    // indices discrete blocks keep as modes aside) needs no restart: the integrator goes on.
    std::vector<char> hit_tag(static_cast<std::size_t>(diagram.num_modes()), 0);
    for (int b = 0; b < diagram.num_blocks(); ++b)
      if (dynamic_cast<const DiscreteBlock*>(&diagram.block(b))) hit_tag[static_cast<std::size_t>(diagram.mode_offset(b))] = 1;
    Eigen::VectorXd x_before(x.size());
    std::vector<int> modes_before(hit_tag.size());
    bool go_on = false;
    for (std::size_t s = 0; s <= bps.size(); ++s) {
      seg_end = s < bps.size() ? bps[s] : tf;
      ctx.set_segment_end(seg_end);
      if (s == 0) {
        ctx.update_modes(t0, x, nullptr);
        rec.record(t0, x, 0, RowKind::sample);
      }
      if (go_on) integ->extend(seg_end);
      else integ->start(seg_start, x, seg_end);
      go_on = false;
      for (; k <= n_grid; ++k) {
        const double g = grid_at(k);
        if (g >= seg_end - merge_at(seg_end)) break;
        // With a writer and CVODE the writer interpolates the row from its step (the
        // solver's thread only steps); else, or after an event or for a step that could
        // pass state_limit, the row is interpolated here.
        if (rec.records_in_step() && step_past(g) && rec.record_in_step(g, k)) {
          t = g;
        } else {
          advance_to(g);
          rec.record(g, x, k, RowKind::sample);
        }
        if (stop.stop_requested())
          throw SimulationError("interrupted by a signal at t = " + fmt_number(g));
      }
      advance_to(seg_end);
      // A sample hit (and nothing else) is no event for the rows: held outputs change there
      // as the output grid shows them, the value after the hit at a grid point on it.
      const bool hit = s < bps.size() && sample_only[s];
      const bool on_grid = k <= n_grid && std::abs(grid_at(k) - seg_end) <= merge_at(seg_end);
      // A sample hit at t_final is taken, as any other: the last row shows its outputs.
      if (s == bps.size() && diagram.sample_hit_at(tf)) ctx.update_modes(tf, x, nullptr);
      // The left limit at a breakpoint, or t_final.
      if (!hit) rec.record(seg_end, x, -1, s < bps.size() ? RowKind::before_event : RowKind::sample);
      const long k_here = on_grid ? k++ : -1;
      if (s < bps.size()) {
        ctx.set_segment_end(s + 1 < bps.size() ? bps[s + 1] : tf);
        if (hit) {
          x_before = x;
          std::copy(ctx.modes().begin(), ctx.modes().end(), modes_before.begin());
        }
        ctx.update_modes(seg_end, x, nullptr);
        if (hit) {
          go_on = (x.array() == x_before.array()).all();
          for (std::size_t m = 0; go_on && m < hit_tag.size(); ++m)
            go_on = hit_tag[m] || ctx.modes()[m] == modes_before[m];
          if (k_here >= 0) rec.record(grid_at(k_here), x, k_here, RowKind::sample);
          ++r.sample_hits;
        } else {
          rec.record(seg_end, x, -1, RowKind::after_event);  // the value after the jump
          ++r.time_events;
        }
      }
      seg_start = seg_end;
    }
    rec.hand_off();
    rec.drain();
    r.complete = true;
  } catch (const SimulationError& e) {
    r.failure = e.what();
    if (integ) t = std::max(t, integ->current_time());
    // The right-hand side refuses to go on once a stop is requested; say so plainly.
    if (stop.stop_requested()) r.failure = "interrupted by a signal at t = " + fmt_number(t);
  } catch (const OutputError& e) {
    sink_failed = true;
    r.failure = std::string("cannot write results: ") + e.what();
  } catch (const std::bad_alloc&) {
    r.failure = "out of memory at t = " + fmt_number(t) + " (" + std::to_string(r.rows()) + " rows recorded)";
  } catch (const std::exception& e) {
    r.failure = std::string("internal error: ") + e.what();
  } catch (...) {  // a plugin block may throw anything
    r.failure = "a block threw a non-standard exception at t = " + fmt_number(t);
  }
  // A failed run keeps what it computed: the rows still held go to the sink.
  if (!r.complete && !sink_failed && rec_storage) {
    try {
      rec_storage->hand_off();
      rec_storage->drain();
    } catch (const SimulationError& e) {
      // The writer thread found a non-finite output in a row before the failure: that
      // came first.
      r.failure = e.what();
    } catch (const std::exception& e) {
      sink_failed = true;
      r.failure += std::string("; cannot write results: ") + e.what();
    }
  }
  r.wall_time = std::chrono::duration<double>(Clock::now() - wall0).count();
  r.t_reached = r.complete ? tf : t;
  if (integ) r.stats = integ->stats();
  r.stats.jacobian_block_evals = ctx.jacobian_block_evals();
  r.rhs_evals = ctx.rhs_evals();
  r.events = ctx.event_counts();
  ctx.set_stop_token({});
  r.x_final = x;
  try {
    sink.finish(r);
  } catch (const std::exception& e) {
    if (r.complete) r.failure = std::string("cannot write results: ") + e.what();
    else if (!sink_failed) r.failure += std::string("; cannot write results: ") + e.what();
    r.complete = false;
  }
  return r;
}

}  // namespace blocksim
