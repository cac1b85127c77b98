#include "framework/settings.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "framework/params.hpp"

namespace blocksim {

using nlohmann::json;

json SolverSettings::to_json() const {
  json j = {{"method", method}};
  if (is_fixed_step()) {
    j["dt"] = dt;
  } else {
    j["rtol"] = rtol;
    j["atol"] = atol;
    j["max_step"] = max_step;
    j["initial_step"] = initial_step;
    if (max_steps > 0) j["max_steps"] = max_steps;  // 0: automatic (SimulationSettings::effective_max_steps)
  }
  return j;
}

namespace {

void read_number(const json& j, const char* key, double& out, const std::string& path,
                 Diagnostics& diags) {
  auto it = j.find(key);
  if (it == j.end()) return;
  if (!it->is_number() || !std::isfinite(it->get<double>())) {
    diags.error(path + "/" + key, std::string(key) + " must be a finite number, got " + brief(*it));
    return;
  }
  out = it->get<double>();
}

}  // namespace

SimulationSettings read_simulation_settings(const json& j, const std::string& path,
                                            Diagnostics& diags) {
  SimulationSettings s;
  if (j.is_null()) return s;
  if (!j.is_object()) {
    diags.error(path, "\"simulation\" must be an object, got " + brief(j));
    return s;
  }
  static const char* known[] = {"t_start",  "t_final",      "output_interval", "solver", "rtol",
                                "atol",     "max_step",     "initial_step",    "max_steps",
                                "dt",       "state_limit", "zeno_events", "zeno_window"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool ok = false;
    for (const char* k : known) ok = ok || it.key() == k;
    if (!ok)
      diags.error(path + "/" + it.key(),
                  "unknown simulation setting \"" + it.key() + "\"" +
                      did_you_mean(it.key(), {std::begin(known), std::end(known)}) +
                      " (known: t_start, t_final, output_interval, solver, rtol, atol, "
                      "max_step, initial_step, max_steps, dt, state_limit, zeno_events, zeno_window)");
  }
  read_number(j, "t_start", s.t_start, path, diags);
  read_number(j, "t_final", s.t_final, path, diags);
  read_number(j, "output_interval", s.output_interval, path, diags);
  read_number(j, "rtol", s.solver.rtol, path, diags);
  read_number(j, "atol", s.solver.atol, path, diags);
  read_number(j, "max_step", s.solver.max_step, path, diags);
  read_number(j, "initial_step", s.solver.initial_step, path, diags);
  read_number(j, "dt", s.solver.dt, path, diags);
  read_number(j, "state_limit", s.state_limit, path, diags);
  read_number(j, "zeno_window", s.zeno_window, path, diags);
  if (auto it = j.find("zeno_events"); it != j.end()) {
    if (!it->is_number_integer())
      diags.error(path + "/zeno_events", "zeno_events must be a whole number, got " + brief(*it));
    else
      s.zeno_events = it->get<long>();
  }
  if (auto it = j.find("max_steps"); it != j.end()) {
    if (!it->is_number_integer())
      diags.error(path + "/max_steps", "max_steps must be a whole number, got " + brief(*it));
    else if (it->get<long>() <= 0)
      diags.error(path + "/max_steps", "max_steps must be > 0, got " + std::to_string(it->get<long>()));
    else
      s.solver.max_steps = it->get<long>();
  }
  if (auto it = j.find("solver"); it != j.end()) {
    if (!it->is_string())
      diags.error(path + "/solver", "solver must be a string, got " + brief(*it));
    else
      s.solver.method = it->get<std::string>();
  }
  check_simulation_settings(s, path, diags);
  return s;
}

json simulation_settings_json(const SimulationSettings& s) {
  return {{"t_start", s.t_start},
          {"t_final", s.t_final},
          {"output_interval", s.effective_output_interval()},
          {"state_limit", s.state_limit},
          {"zeno_events", s.zeno_events},
          {"zeno_window", s.zeno_window},
          {"solver", s.solver.method},
          {"rtol", s.solver.rtol},
          {"atol", s.solver.atol},
          {"max_step", s.solver.max_step},
          {"initial_step", s.solver.initial_step},
          {"max_steps", s.effective_max_steps()},
          {"dt", s.solver.dt}};
}

void check_simulation_settings(const SimulationSettings& s, const std::string& path,
                               Diagnostics& diags) {
  bool known = false;
  for (const char* m : kSolverMethods) known = known || s.solver.method == m;
  if (!known)
    diags.error(path + "/solver", "unknown solver \"" + s.solver.method +
                                      "\" (known: bdf, adams, rk4, euler)");
  auto positive = [&](const char* key, double v) {
    if (!(v > 0))
      diags.error(path + "/" + key, std::string(key) + " must be > 0, got " + fmt_number(v));
  };
  auto nonnegative = [&](const char* key, double v) {
    if (!(v >= 0))
      diags.error(path + "/" + key, std::string(key) + " must be >= 0, got " + fmt_number(v));
  };
  // Every number finite first: inf passes "> 0" and would silently mean "no limit".
  bool finite = true;
  auto require_finite = [&](const char* key, double v) {
    if (!std::isfinite(v)) {
      diags.error(path + "/" + key, std::string(key) + " must be a finite number, got " + fmt_number(v));
      finite = false;
    }
  };
  require_finite("t_start", s.t_start);
  require_finite("t_final", s.t_final);
  require_finite("output_interval", s.output_interval);
  require_finite("rtol", s.solver.rtol);
  require_finite("atol", s.solver.atol);
  require_finite("dt", s.solver.dt);
  require_finite("max_step", s.solver.max_step);
  require_finite("initial_step", s.solver.initial_step);
  require_finite("state_limit", s.state_limit);
  require_finite("zeno_window", s.zeno_window);
  if (!finite) return;
  positive("rtol", s.solver.rtol);
  positive("atol", s.solver.atol);
  positive("dt", s.solver.dt);
  positive("state_limit", s.state_limit);
  positive("zeno_window", s.zeno_window);
  if (s.zeno_events < 2)
    diags.error(path + "/zeno_events", "zeno_events must be >= 2, got " + std::to_string(s.zeno_events));
  nonnegative("max_step", s.solver.max_step);
  nonnegative("initial_step", s.solver.initial_step);
  nonnegative("output_interval", s.output_interval);
  if (s.solver.max_steps < 0)
    diags.error(path + "/max_steps",
                "max_steps must be > 0, got " + std::to_string(s.solver.max_steps));
  if (!(s.t_final > s.t_start))
    diags.error(path + "/t_final", "t_final must be > t_start, got t_start = " +
                                       fmt_number(s.t_start) + ", t_final = " +
                                       fmt_number(s.t_final));
  const double span = s.t_final - s.t_start;
  if (!std::isfinite(span)) {
    diags.error(path + "/t_final", "t_final - t_start = " + fmt_number(span) + " is not a finite time span");
    return;
  }
  if (span > 0 && s.output_interval > 0 && span / s.output_interval > 1e8)
    diags.error(path + "/output_interval",
                "output_interval " + fmt_number(s.output_interval) + " gives more than 1e8 rows");
  if (span > 0 && s.solver.is_fixed_step() && s.solver.dt > 0 && span / s.solver.dt > 1e10)
    diags.error(path + "/dt", "dt " + fmt_number(s.solver.dt) + " gives more than 1e10 steps");
  if (span > 0 && s.solver.is_fixed_step() && s.solver.dt > span)
    diags.error(path + "/dt", "dt = " + fmt_number(s.solver.dt) + " is larger than the time span t_final - t_start = " +
                                  fmt_number(span) + " (" + s.solver.method + " would take no step)");
  // A step the time cannot resolve: t + dt rounds, and the method integrates a wrong span.
  const double t_big = std::max(std::abs(s.t_start), std::abs(s.t_final));
  const double ulp = std::nextafter(t_big, std::numeric_limits<double>::infinity()) - t_big;
  if (span > 0 && s.solver.is_fixed_step() && s.solver.dt > 0 && s.solver.dt < 1e3 * ulp)
    diags.error(path + "/dt", "dt = " + fmt_number(s.solver.dt) + " is below the resolution of the time near t = " +
                                  fmt_number(t_big) + " (one ulp is " + fmt_number(ulp) +
                                  "; steps would be rounded): shift t_start towards 0 or use a larger dt");
}

}  // namespace blocksim
