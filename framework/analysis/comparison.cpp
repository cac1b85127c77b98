#include "framework/analysis/comparison.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "framework/core/diagnostics.hpp"
#include "framework/core/params.hpp"

namespace blocksim {

SolverConfig parse_solver_config(const std::string& text, const SimulationSettings& run, const std::string& what) {
  const SolverSettings& base = run.solver;
  SolverConfig c;
  c.label = text;
  const auto colon = text.find(':');
  const std::string method = text.substr(0, colon);
  // The base's settings as a "simulation" object, the configuration's keys on top, read back
  // by the one settings reader (so a bad value gets the message a diagram would get).
  // Over the run's own time span: a fixed step is checked against it (dt larger than the
  // span, or below the time's resolution near t_start).
  SimulationSettings start;
  start.t_start = run.t_start;
  start.t_final = run.t_final;
  start.solver = base.for_method(method);
  nlohmann::json j = simulation_settings_json(start);
  j.erase("max_steps");  // effective_max_steps(): keep "automatic" automatic
  if (base.max_steps > 0) j["max_steps"] = base.max_steps;
  Diagnostics d;
  bool rtol_given = false, atol_given = false;
  if (colon != std::string::npos) {
    std::stringstream ss(text.substr(colon + 1));
    for (std::string kv; std::getline(ss, kv, ',');) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos) {
        d.error(what, "\"" + text + "\": expected key=value, got \"" + kv + "\"");
        continue;
      }
      const std::string k = kv.substr(0, eq), v = kv.substr(eq + 1);
      if (std::find(std::begin(kSolverSettingKeys), std::end(kSolverSettingKeys), k) == std::end(kSolverSettingKeys)) {
        std::string known;
        for (const char* key : kSolverSettingKeys) known += std::string(known.empty() ? "" : ", ") + key;
        d.error(what, "\"" + text + "\": unknown option \"" + k + "\" (known: " + known + ")");
        continue;
      }
      rtol_given = rtol_given || k == "rtol";
      atol_given = atol_given || k == "atol";
      // A number where it reads as one, true/false, else the text.
      nlohmann::json value = v;
      if (v == "true" || v == "false")
        value = v == "true";
      else if (!v.empty()) {
        try {
          std::size_t used = 0;
          const double x = std::stod(v, &used);
          if (used == v.size()) {
            if (x == std::floor(x) && std::abs(x) < 1e15)
              value = static_cast<long long>(x);
            else
              value = x;
          }
        } catch (const std::exception&) {
        }
      }
      j[k] = value;
    }
  }
  j["solver"] = method;
  Diagnostics rd;
  SimulationSettings read = read_simulation_settings(j, "", rd);
  for (const auto& item : rd.items()) d.error(what, "\"" + text + "\": " + item.message);
  if (!d.empty()) throw InputError(what, d);
  c.settings = read.solver;
  c.settings.atol_per_state = base.atol_per_state;
  // rtol without atol: atol keeps its ratio to rtol (the base's atol / rtol), so a tight
  // reference is tight in both (bdf:rtol=1e-12 with a base of 1e-6, 1e-8 gets atol 1e-14).
  if (rtol_given && !atol_given && base.rtol > 0 && c.settings.rtol > 0)
    c.settings.atol = base.atol * (c.settings.rtol / base.rtol);
  return c;
}

namespace {

ComparisonRow run_row(const CompiledDiagram& d, const SimulationSettings& base, const SolverConfig& c,
                      SimulationResult& result, StopToken stop) {
  SimulationSettings s = base;
  set_atol(s, c.settings.atol);  // scales the diagram's per-state tolerances alike
  s.solver = c.settings;
  result = simulate(d, s, stop);
  ComparisonRow row;
  row.label = c.label;
  row.settings = c.settings;
  row.complete = result.complete;
  row.failure = result.failure;
  row.t_reached = result.t_reached;
  row.stats = result.stats;
  row.rhs_evals = result.rhs_evals;
  row.events = result.state_events + result.time_events;
  row.wall_time = result.wall_time;
  return row;
}

// Value of column c of r at time t, linear between rows (at a duplicate time, the later row).
double interpolate(const SimulationResult& r, std::size_t c, double t, std::size_t& hint) {
  while (hint + 1 < r.rows() && r.times[hint + 1] <= t) ++hint;
  if (r.times[hint] == t || hint + 1 >= r.rows()) return r.at(hint, c);
  const double t0 = r.times[hint], t1 = r.times[hint + 1];
  const double w = (t - t0) / (t1 - t0);
  return (1 - w) * r.at(hint, c) + w * r.at(hint + 1, c);
}

}  // namespace

Comparison compare_solvers(const CompiledDiagram& d, const SimulationSettings& base, const SolverConfig& reference,
                           const std::vector<SolverConfig>& configs, const std::vector<std::string>& signals,
                           StopToken stop, const ReferenceSolution* known) {
  Comparison out;
  out.diagram = d.name();
  // The known solution's elements as logged columns ("hires.y" -> hires.y[0], ...).
  std::vector<std::pair<std::string, double>> known_at_end;
  if (known && known->given()) {
    if (known->t != base.t_final)
      throw InputError("the diagram's reference solution is at t = " + fmt_number(known->t) +
                       ", the run ends at t_final = " + fmt_number(base.t_final) +
                       " (significant digits are measured at the end point)");
    for (const auto& [signal, xs] : known->values)
      for (std::size_t i = 0; i < xs.size(); ++i)
        known_at_end.emplace_back(signal + "[" + std::to_string(i) + "]", xs[i]);
    out.reference_source = known->source.empty() ? "the diagram's reference" : known->source;
  }
  auto score = [&](ComparisonRow& row, const SimulationResult& r) {
    if (known_at_end.empty() || !r.complete || r.rows() == 0) return;
    double worst = 0;
    for (const auto& [col, value] : known_at_end) {
      const int c = r.column(col);
      if (c < 0) throw InputError("reference/values: no logged column " + col + " (log the signal, or fix its name)");
      const double e =
          std::abs(r.at(r.rows() - 1, static_cast<std::size_t>(c)) - value) / std::max(std::abs(value), 1e-300);
      if (!(e <= worst)) worst = e, row.scd_element = col;
    }
    row.scd = worst > 0 ? -std::log10(worst) : std::numeric_limits<double>::infinity();
  };
  SimulationResult ref;
  out.reference = run_row(d, base, reference, ref, stop);
  score(out.reference, ref);
  std::vector<std::size_t> cols;  // compared columns
  for (std::size_t c = 0; c < ref.columns.size(); ++c) {
    bool keep = signals.empty();
    for (const auto& s : signals) keep = keep || ref.columns[c].rfind(s, 0) == 0;
    if (keep) {
      cols.push_back(c);
      out.signals.push_back(ref.columns[c]);
    }
  }
  if (cols.empty()) throw InputError("--signals: no logged column starts with any of the given names");
  const std::size_t nc = ref.columns.size();
  // The grid: the reference's times, each once (the later of an event's two rows).
  std::vector<std::size_t> grid_rows;
  for (std::size_t i = 0; i < ref.rows(); ++i) {
    if (i + 1 < ref.rows() && ref.times[i + 1] == ref.times[i]) continue;
    grid_rows.push_back(i);
    out.grid.push_back(ref.times[i]);
  }
  std::vector<double> scale(nc, 0.0);
  for (std::size_t i : grid_rows)
    for (std::size_t c : cols) scale[c] = std::max(scale[c], std::abs(ref.at(i, c)));
  for (std::size_t c = 0; c < nc; ++c) scale[c] = std::max(scale[c], 1e-300);

  for (const auto& cfg : configs) {
    SimulationResult r;
    ComparisonRow row = run_row(d, base, cfg, r, stop);
    row.error_over_time.assign(out.grid.size(), std::numeric_limits<double>::quiet_NaN());
    double sum_sq = 0;
    long count = 0;
    std::vector<std::size_t> hints(nc, 0);
    for (std::size_t g = 0; g < grid_rows.size(); ++g) {
      const double t = out.grid[g];
      if (r.rows() == 0 || t > r.times.back()) break;
      double worst = 0;
      for (std::size_t c : cols) {
        const double v = interpolate(r, c, t, hints[c]);
        const double e = std::abs(v - ref.at(grid_rows[g], c));
        const double rel = std::isfinite(e) ? e / scale[c] : std::numeric_limits<double>::infinity();
        if (!(e <= row.max_abs_error)) {
          row.max_abs_error = e;
          row.max_abs_signal = ref.columns[c];
        }
        if (!(rel <= row.max_rel_error)) {
          row.max_rel_error = rel;
          row.max_rel_signal = ref.columns[c];
        }
        worst = std::max(worst, rel);
        sum_sq += rel * rel;
        ++count;
      }
      row.error_over_time[g] = worst;
    }
    row.rms_rel_error = count ? std::sqrt(sum_sq / static_cast<double>(count)) : 0.0;
    score(row, r);
    out.rows.push_back(std::move(row));
  }
  return out;
}

nlohmann::json Comparison::to_json() const {
  auto row_json = [](const ComparisonRow& r) {
    nlohmann::json j{{"config", r.label},
                     {"settings", r.settings.to_json()},
                     {"complete", r.complete},
                     {"failure", r.failure},
                     {"t_reached", r.t_reached},
                     {"steps", r.stats.steps},
                     {"rhs_evals", r.rhs_evals},
                     {"jac_evals", r.stats.jac_evals},
                     {"jacobian_block_evals", r.stats.jacobian_block_evals},
                     {"newton_iters", r.stats.newton_iters},
                     {"events", r.events},
                     {"wall_time_s", r.wall_time},
                     {"max_abs_error", r.max_abs_error},
                     {"max_abs_error_signal", r.max_abs_signal},
                     {"max_rel_error", r.max_rel_error},
                     {"max_rel_error_signal", r.max_rel_signal},
                     {"rms_rel_error", r.rms_rel_error}};
    // Significant correct digits against the diagram's reference solution (null: no
    // reference, or the run did not finish; a value past 16 is written as 16).
    if (!std::isnan(r.scd) || r.complete)
      j["scd"] = std::isnan(r.scd) ? nlohmann::json() : nlohmann::json(std::min(r.scd, 16.0));
    if (!r.scd_element.empty()) j["scd_element"] = r.scd_element;
    return j;
  };
  nlohmann::json j = {{"diagram", diagram}, {"signals", signals}, {"reference", row_json(reference)}};
  if (!reference_source.empty()) j["reference_solution"] = reference_source;
  j["reference"].erase("max_abs_error");
  j["configs"] = nlohmann::json::array();
  for (const auto& r : rows) {
    j["configs"].push_back(row_json(r));
    j["configs"].back()["verdict"] = r.complete ? r.verdict(inaccurate_above) : "failed";
  }
  j["inaccurate_above"] = inaccurate_above;
  return j;
}

namespace {
std::string sci(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return "inf";
  std::ostringstream os;
  os << std::setprecision(3) << std::scientific << v;
  return os.str();
}
std::string status(const ComparisonRow& r, double limit) {
  if (!r.complete) return "FAILED at t = " + fmt_number(r.t_reached) + ": " + r.failure;
  return r.verdict(limit);
}
std::string digits(double scd) {
  if (std::isnan(scd)) return "-";
  std::ostringstream os;
  os << std::fixed << std::setprecision(2) << std::min(scd, 16.0);
  return os.str();
}
std::string tolerances(const SolverSettings& s) {
  std::ostringstream os;
  if (s.is_fixed_step())
    os << "dt " << s.dt;
  else
    os << "rtol " << s.rtol << ", atol " << s.atol;
  return os.str();
}
}  // namespace

std::string Comparison::to_markdown() const {
  std::ostringstream os;
  os << "Solver comparison for `" << diagram << "`; reference `" << reference.label << "` ("
     << tolerances(reference.settings) << "; " << (reference.complete ? "ok" : "FAILED: " + reference.failure) << ", "
     << reference.stats.steps << " steps). Errors are relative to each signal's largest magnitude in the reference; "
     << "a run whose largest relative error is above " << inaccurate_above << " is marked inaccurate.\n\n";
  const bool scd = !reference_source.empty();
  if (scd)
    os << "Significant correct digits (scd) at t_final: -log10 of the largest relative error against the reference "
          "solution ("
       << reference_source << "); the reference run scores " << digits(reference.scd) << ".\n\n";
  os << "| config | result | steps | RHS evals | Jacobians | Newton iters | events | wall [s] | "
     << (scd ? "scd | " : "") << "max rel error | worst signal | RMS rel error | max abs error |\n";
  os << "|---|---|---|---|---|---|---|---|" << (scd ? "---|" : "") << "---|---|---|---|\n";
  for (const auto& r : rows)
    os << "| `" << r.label << "` (" << tolerances(r.settings) << ") | " << status(r, inaccurate_above) << " | "
       << r.stats.steps << " | " << r.rhs_evals << " | " << r.stats.jac_evals << " | " << r.stats.newton_iters << " | "
       << r.events << " | " << sci(r.wall_time) << " | " << (scd ? digits(r.scd) + " | " : "") << sci(r.max_rel_error)
       << " | `" << r.max_rel_signal << "` | " << sci(r.rms_rel_error) << " | " << sci(r.max_abs_error) << " (`"
       << r.max_abs_signal << "`) |\n";
  return os.str();
}

std::string Comparison::to_csv() const {
  std::ostringstream os;
  os << "config,complete,failure,t_reached,steps,rhs_evals,jac_evals,jacobian_block_evals,newton_iters,events,wall_"
        "time_s,"
        "max_rel_error,max_rel_error_signal,rms_rel_error,max_abs_error,max_abs_error_signal,scd\n";
  auto quote = [](const std::string& s) {
    std::string o = "\"";
    for (char c : s) o += c == '"' ? std::string("\"\"") : std::string(1, c);
    return o + "\"";
  };
  for (const auto& r : rows)
    os << quote(r.label) << "," << (r.complete ? 1 : 0) << "," << quote(r.failure) << "," << r.t_reached << ","
       << r.stats.steps << "," << r.rhs_evals << "," << r.stats.jac_evals << "," << r.stats.jacobian_block_evals << ","
       << r.stats.newton_iters << "," << r.events << "," << r.wall_time << "," << r.max_rel_error << ","
       << r.max_rel_signal << "," << r.rms_rel_error << "," << r.max_abs_error << "," << r.max_abs_signal << ","
       << (std::isnan(r.scd) ? std::string() : digits(r.scd)) << "\n";
  return os.str();
}

std::string Comparison::to_text() const {
  std::ostringstream os;
  os << "reference " << reference.label << " (" << tolerances(reference.settings)
     << "): " << (reference.complete ? "ok" : "FAILED: " + reference.failure) << ", " << reference.stats.steps
     << " steps\n(a run is \"inaccurate\" when its largest relative error is above " << inaccurate_above << ")\n";
  if (!reference_source.empty())
    os << "scd: significant correct digits at t_final against " << reference_source
       << " (the reference run: " << digits(reference.scd) << ")\n";
  os << std::left << std::setw(22) << "config" << std::setw(11) << "result" << std::right << std::setw(9) << "steps"
     << std::setw(11) << "RHS evals" << std::setw(8) << "Jacs" << std::setw(8) << "events" << std::setw(11)
     << "wall [s]" << std::setw(12) << "max rel err" << (reference_source.empty() ? "" : "    scd")
     << "  worst signal\n";
  for (const auto& r : rows) {
    // A long label gets a line of its own, the numbers below it.
    if (r.label.size() >= 22)
      os << r.label << "\n" << std::string(22, ' ');
    else
      os << std::left << std::setw(22) << r.label;
    os << std::left << std::setw(11) << (r.complete ? r.verdict(inaccurate_above) : "FAILED") << std::right
       << std::setw(9) << r.stats.steps << std::setw(11) << r.rhs_evals << std::setw(8) << r.stats.jac_evals
       << std::setw(8) << r.events << std::setw(11) << sci(r.wall_time) << std::setw(12) << sci(r.max_rel_error)
       << (reference_source.empty() ? std::string() : (std::ostringstream() << std::setw(7) << digits(r.scd)).str())
       << "  " << r.max_rel_signal << "\n";
    os << "    " << tolerances(r.settings) << (r.complete ? "" : ": " + r.failure) << "\n";
  }
  return os.str();
}

}  // namespace blocksim
