#include "framework/simulator.hpp"

#include <chrono>
#include <cmath>

#include "framework/diagnostics.hpp"
#include "framework/params.hpp"

namespace blocksim {

int SimulationResult::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return static_cast<int>(i);
  return -1;
}

namespace {

class Recorder {
 public:
  Recorder(RunContext& d, SimulationResult& r, double limit, const SolverSettings& solver)
      : d_(d), r_(r), row_(static_cast<std::size_t>(d.diagram().logged_width())), limit_(limit) {
    if (solver.is_fixed_step())
      hint_ = "; with " + solver.method + " at dt = " + fmt_number(solver.dt) +
              " this is typically a step beyond the method's stability limit (see `blocksim stiffness`)";
  }
  // Evaluates every output at (t, x) and appends a row; stops a diverging run.
  void record(double t, const Eigen::VectorXd& x) {
    for (Eigen::Index i = 0; i < x.size(); ++i)
      if (!(std::abs(x[i]) <= limit_))
        throw SimulationError("the solution diverges: " + d_.describe_state(static_cast<int>(i)) +
                              " = " + fmt_number(x[i]) + " at t = " + fmt_number(t) +
                              " is beyond state_limit = " + fmt_number(limit_) + hint_ +
                              " (raise --state-limit if such values are expected)");
    if (!d_.eval_logged(t, x.data())) throw SimulationError(d_.last_fault());
    d_.copy_logged(row_.data());
    r_.times.push_back(t);
    r_.values.insert(r_.values.end(), row_.begin(), row_.end());
  }

 private:
  RunContext& d_;
  SimulationResult& r_;
  std::vector<double> row_;
  double limit_;
  std::string hint_;
};

}  // namespace

SimulationResult simulate(const CompiledDiagram& diagram, const SimulationSettings& settings, StopToken stop) {
  try {
    RunContext ctx(diagram);
    return simulate(ctx, settings, stop);
  } catch (const std::bad_alloc&) {
    SimulationResult r;
    r.columns = diagram.logged_columns();
    r.t_reached = settings.t_start;
    r.failure = "out of memory while setting up the run";
    return r;
  }
}

SimulationResult simulate(RunContext& ctx, const SimulationSettings& settings, StopToken stop) {
  const CompiledDiagram& diagram = ctx.diagram();
  SimulationResult r;
  r.columns = diagram.logged_columns();
  const double t0 = settings.t_start, tf = settings.t_final;
  const double h = settings.effective_output_interval();
  const std::vector<double> bps = diagram.breakpoints(t0, tf);
  const auto n_grid = static_cast<long>(std::floor((tf - t0) / h + 1e-9));
  r.times.reserve(static_cast<std::size_t>(n_grid) + 2 * bps.size() + 2);
  r.values.reserve(r.times.capacity() * r.columns.size());

  Eigen::VectorXd x(diagram.size());
  diagram.initial_state(x);
  ctx.reset();
  ctx.set_stop_token(stop);
  std::unique_ptr<Integrator> integ;
  Recorder rec(ctx, r, settings.state_limit, settings.solver);
  const auto wall0 = std::chrono::steady_clock::now();
  double t = t0;
  const double merge = 1e-9 * h;  // grid points this close to a segment end merge with it
  // The last zeno_events event times, for the Zeno guard.
  std::vector<double> recent(static_cast<std::size_t>(settings.zeno_events), -1e300);
  std::size_t recent_at = 0;
  double seg_end = t0;

  // A state event at te: the row before, new modes (and state resets), the row after.
  auto handle_event = [&](double te) {
    t = te;
    rec.record(te, x);
    ctx.update_modes(te, x, integ->root_directions().data());
    rec.record(te, x);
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
  auto advance_to = [&](double tout) {
    for (;;) {
      const AdvanceResult res = integ->advance(tout, x);
      if (!res.root) break;
      handle_event(res.t);
    }
    t = tout;
  };

  try {
    integ = make_integrator(settings.solver, ctx);
    long k = 1;  // next grid index
    double seg_start = t0;
    for (std::size_t s = 0; s <= bps.size(); ++s) {
      seg_end = s < bps.size() ? bps[s] : tf;
      ctx.set_segment_end(seg_end);
      if (s == 0) {
        ctx.update_modes(t0, x, nullptr);
        rec.record(t0, x);
      }
      integ->start(seg_start, x, seg_end);
      for (; k <= n_grid; ++k) {
        const double g = t0 + static_cast<double>(k) * h;
        if (g >= seg_end - merge) break;
        advance_to(g);
        rec.record(g, x);
        if (stop.stop_requested())
          throw SimulationError("interrupted by a signal at t = " + fmt_number(g));
      }
      advance_to(seg_end);
      rec.record(seg_end, x);  // the left limit at a breakpoint, or t_final
      if (k <= n_grid && std::abs(t0 + static_cast<double>(k) * h - seg_end) <= merge) ++k;
      if (s < bps.size()) {
        ctx.set_segment_end(s + 1 < bps.size() ? bps[s + 1] : tf);
        ctx.update_modes(seg_end, x, nullptr);
        rec.record(seg_end, x);  // the value after the jump
        ++r.time_events;
      }
      seg_start = seg_end;
    }
    r.complete = true;
  } catch (const SimulationError& e) {
    r.failure = e.what();
    if (integ) t = std::max(t, integ->current_time());
    // The right-hand side refuses to go on once a stop is requested; say so plainly.
    if (stop.stop_requested()) r.failure = "interrupted by a signal at t = " + fmt_number(t);
  } catch (const std::bad_alloc&) {
    r.failure = "out of memory at t = " + fmt_number(t) + " (" + std::to_string(r.rows()) + " rows recorded)";
  } catch (const std::exception& e) {
    r.failure = std::string("internal error: ") + e.what();
  } catch (...) {  // a plugin block may throw anything
    r.failure = "a block threw a non-standard exception at t = " + fmt_number(t);
  }
  r.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  r.t_reached = r.complete ? tf : t;
  if (integ) r.stats = integ->stats();
  r.rhs_evals = ctx.rhs_evals();
  r.events = ctx.event_counts();
  ctx.set_stop_token({});
  r.x_final = x;
  return r;
}

}  // namespace blocksim
