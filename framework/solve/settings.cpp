#include "framework/solve/settings.hpp"

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <cmath>
#include <limits>

#include "framework/core/params.hpp"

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
    if (method == "dirk" || method == "erk")
      j["table"] = table.empty() ? (method == "dirk" ? "ESDIRK436L2SA_6_3_4" : "DORMAND_PRINCE_7_4_5") : table;
    if (method == "bdf" || method == "dirk") {
      j["jacobian"] = jacobian;
      j["linear_solver"] = linear_solver;
    }
    if (max_order > 0) j["max_order"] = max_order;
    if (stability_limit_detection) j["stability_limit_detection"] = true;
    if (max_nonlinear_iters > 0) j["max_nonlinear_iters"] = max_nonlinear_iters;
    if (nonlinear_conv_coef > 0) j["nonlinear_conv_coef"] = nonlinear_conv_coef;
    if (max_error_test_fails > 0) j["max_error_test_fails"] = max_error_test_fails;
    if (predictor > 0) j["predictor"] = predictor;
    if (profile) j["profile"] = true;
  }
  return j;
}

SolverSettings SolverSettings::for_method(const std::string& m) const {
  SolverSettings s = *this;
  if (m != method) {
    const SolverSettings d;
    s.table = d.table;
    s.max_order = d.max_order;
    s.stability_limit_detection = d.stability_limit_detection;
    s.predictor = d.predictor;
  }
  s.method = m;
  return s;
}

namespace {

void read_number(const json& j, const char* key, double& out, const std::string& path, Diagnostics& diags) {
  auto it = j.find(key);
  if (it == j.end()) return;
  if (!it->is_number() || !std::isfinite(it->get<double>())) {
    diags.error(path + "/" + key, std::string(key) + " must be a finite number, got " + brief(*it));
    return;
  }
  out = it->get<double>();
}

}  // namespace

// The shortest decimal that reads back as v, with `exp10` added to its exponent, read back:
// 0.4 and 3 give 4e2 exactly (as a user who wrote 400 would get), not 0.4 * 1000.
static double shifted_decimal(double v, int exp10) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf - 8, v, std::chars_format::scientific);
  // "d.ddde[+-]xx": add exp10 to the exponent.
  std::string s(buf, res.ptr);
  const auto e = s.find('e');
  const int ex = std::stoi(s.substr(e + 1)) + exp10;
  s = s.substr(0, e) + "e" + std::to_string(ex);
  return std::strtod(s.c_str(), nullptr);
}

static void read_output_times(const json& v, const std::string& path, std::vector<double>& out, Diagnostics& diags) {
  constexpr double kMaxTimes = 1e8;
  if (v.is_array()) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number()) {
        diags.error(path + "/" + std::to_string(i), "an output time must be a number, got " + brief(v[i]));
        return;
      }
      out.push_back(v[i].get<double>());
    }
    if (out.empty()) diags.error(path, "output_times is an empty list");
    return;
  }
  if (!v.is_object()) {
    diags.error(path,
                "output_times must be a list of times, {\"log_from\": a, \"to\": b, \"per_decade\": n} or "
                "{\"from\": a, \"to\": b, \"num\": n}, got " +
                    brief(v));
    return;
  }
  const bool log = v.contains("log_from");
  const std::vector<std::string> keys =
      log ? std::vector<std::string>{"log_from", "to", "per_decade"} : std::vector<std::string>{"from", "to", "num"};
  for (auto it = v.begin(); it != v.end(); ++it)
    if (std::find(keys.begin(), keys.end(), it.key()) == keys.end()) {
      diags.error(path + "/" + it.key(), "unknown key \"" + it.key() + "\" (" +
                                             (log ? "a log-spaced range has log_from, to, per_decade"
                                                  : "a range has from, to, num; or log_from, to, per_decade") +
                                             ")");
      return;
    }
  for (const auto& k : keys)
    if (!v.contains(k) || !v[k].is_number()) {
      diags.error(path + "/" + k,
                  "\"" + k + "\" must be a number" + (v.contains(k) ? ", got " + brief(v[k]) : " (missing)"));
      return;
    }
  const double a = v[keys[0]].get<double>(), b = v["to"].get<double>();
  if (!v[keys[2]].is_number_integer() || v[keys[2]].get<long>() < 1) {
    diags.error(path + "/" + keys[2], keys[2] + " must be a whole number >= 1, got " + brief(v[keys[2]]));
    return;
  }
  const long n = v[keys[2]].get<long>();
  if (!std::isfinite(a) || !std::isfinite(b) || !(b > a) || (log && !(a > 0))) {
    diags.error(path, log ? "a log-spaced range needs 0 < log_from < to" : "a range needs from < to");
    return;
  }
  if (log) {
    const double count = std::log10(b / a) * static_cast<double>(n) + 1;
    if (count > kMaxTimes) {
      diags.error(path, "more than 1e8 output times");
      return;
    }
    for (long i = 0;; ++i) {
      const long q = i / n, r = i % n;
      const double base = r == 0 ? a : a * std::pow(10.0, static_cast<double>(r) / static_cast<double>(n));
      const double t = shifted_decimal(base, static_cast<int>(q));
      if (t > b * (1 + 1e-12)) break;
      out.push_back(std::min(t, b));
    }
    return;
  }
  if (n > kMaxTimes) {
    diags.error(path + "/num", "more than 1e8 output times");
    return;
  }
  for (long i = 0; i < n; ++i)
    out.push_back(n == 1 ? b : a + (b - a) * static_cast<double>(i) / static_cast<double>(n - 1));
}

void set_atol(SimulationSettings& s, double atol) {
  if (s.solver.atol > 0 && atol != s.solver.atol)
    for (auto& [block, tol] : s.state_atol)
      for (double& a : tol) a *= atol / s.solver.atol;
  s.solver.atol = atol;
}

ReferenceSolution read_reference_solution(const json& j, const std::string& path, Diagnostics& diags) {
  ReferenceSolution r;
  if (!j.is_object()) {
    diags.error(path,
                "\"reference\" must be an object {\"t\": time, \"values\": {\"block.port\": [...]}, \"source\": text}");
    return r;
  }
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "t" && it.key() != "values" && it.key() != "source")
      diags.error(path + "/" + it.key(), "unknown reference key \"" + it.key() + "\" (known: t, values, source)");
  if (!j.contains("t") || !j["t"].is_number() || !std::isfinite(j["t"].get<double>()))
    diags.error(path + "/t", "the reference needs \"t\", a finite time");
  else
    r.t = j["t"].get<double>();
  if (j.contains("source") && !j["source"].is_string())
    diags.error(path + "/source", "source must be a string");
  else
    r.source = j.value("source", "");
  const auto v = j.find("values");
  if (v == j.end() || !v->is_object() || v->empty()) {
    diags.error(path + "/values", "the reference needs \"values\": {\"block.port\": [elements]}");
    return r;
  }
  for (const auto& [signal, list] : v->items()) {
    std::vector<double> xs;
    if (list.is_number())
      xs.push_back(list.get<double>());
    else if (list.is_array())
      for (const auto& e : list) xs.push_back(e.is_number() ? e.get<double>() : std::nan(""));
    if (xs.empty() || std::any_of(xs.begin(), xs.end(), [](double x) { return !std::isfinite(x); })) {
      diags.error(path + "/values/" + signal, "reference values are finite numbers, got " + brief(list));
      continue;
    }
    r.values.emplace_back(signal, std::move(xs));
  }
  return r;
}

namespace {

// Every key of "simulation" must be a known setting.
void check_setting_names(const json& j, const std::string& path, Diagnostics& diags) {
  static const char* known[] = {"t_start",
                                "t_final",
                                "output_interval",
                                "solver",
                                "rtol",
                                "atol",
                                "max_step",
                                "initial_step",
                                "max_steps",
                                "dt",
                                "state_limit",
                                "zeno_events",
                                "zeno_window",
                                "output_times",
                                "state_atol",
                                "jacobian",
                                "linear_solver",
                                "table",
                                "max_order",
                                "stability_limit_detection",
                                "max_nonlinear_iters",
                                "nonlinear_conv_coef",
                                "max_error_test_fails",
                                "predictor",
                                "profile"};
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool ok = false;
    for (const char* k : known) ok = ok || it.key() == k;
    if (!ok)
      diags.error(path + "/" + it.key(),
                  "unknown simulation setting \"" + it.key() + "\"" +
                      did_you_mean(it.key(), {std::begin(known), std::end(known)}) +
                      " (known: t_start, t_final, output_interval, solver, rtol, atol, "
                      "max_step, initial_step, max_steps, dt, state_limit, zeno_events, zeno_window, "
                      "output_times, state_atol, jacobian, linear_solver, table, max_order, "
                      "stability_limit_detection, max_nonlinear_iters, nonlinear_conv_coef, "
                      "max_error_test_fails, predictor, profile)");
  }
}

// "state_atol": {"block": atol or [one per state]}.
void read_state_atol(const json& j, const std::string& path, SimulationSettings& s, Diagnostics& diags) {
  if (auto it = j.find("state_atol"); it != j.end()) {
    if (!it->is_object()) {
      diags.error(path + "/state_atol",
                  "state_atol must be an object {\"block\": atol or [one per state]}, got " + brief(*it));
    } else {
      for (const auto& [block, v] : it->items()) {
        std::vector<double> tol;
        if (v.is_number())
          tol.push_back(v.get<double>());
        else if (v.is_array())
          for (const auto& e : v) tol.push_back(e.is_number() ? e.get<double>() : std::nan(""));
        if (tol.empty() ||
            std::any_of(tol.begin(), tol.end(), [](double a) { return !(a > 0) || !std::isfinite(a); })) {
          diags.error(path + "/state_atol/" + block,
                      "an absolute tolerance is a number > 0 or a list of them, got " + brief(v));
          continue;
        }
        s.state_atol.emplace_back(block, std::move(tol));
      }
    }
  }
}

}  // namespace

SimulationSettings read_simulation_settings(const json& j, const std::string& path, Diagnostics& diags) {
  SimulationSettings s;
  if (j.is_null()) return s;
  if (!j.is_object()) {
    diags.error(path, "\"simulation\" must be an object, got " + brief(j));
    return s;
  }
  check_setting_names(j, path, diags);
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
  read_number(j, "nonlinear_conv_coef", s.solver.nonlinear_conv_coef, path, diags);
  for (const auto& [key, field] : {std::pair<const char*, int*>{"max_order", &s.solver.max_order},
                                   {"max_nonlinear_iters", &s.solver.max_nonlinear_iters},
                                   {"max_error_test_fails", &s.solver.max_error_test_fails},
                                   {"predictor", &s.solver.predictor}})
    if (auto it = j.find(key); it != j.end()) {
      if (!it->is_number_integer() || it->get<long long>() < -1'000'000 || it->get<long long>() > 1'000'000)
        diags.error(path + "/" + key, std::string(key) + " must be a whole number, got " + brief(*it));
      else
        *field = it->get<int>();
    }
  for (const auto& [key, field] :
       {std::pair<const char*, bool*>{"stability_limit_detection", &s.solver.stability_limit_detection},
        {"profile", &s.solver.profile}})
    if (auto it = j.find(key); it != j.end()) {
      if (!it->is_boolean())
        diags.error(path + "/" + key, std::string(key) + " must be true or false, got " + brief(*it));
      else
        *field = it->get<bool>();
    }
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
  if (auto it = j.find("output_times"); it != j.end()) {
    if (j.contains("output_interval"))
      diags.error(path + "/output_times", "give output_interval or output_times, not both");
    read_output_times(*it, path + "/output_times", s.output_times, diags);
  }
  read_state_atol(j, path, s, diags);
  for (const char* key : {"jacobian", "linear_solver", "table"})
    if (auto it = j.find(key); it != j.end()) {
      const std::string k = key;
      if (!it->is_string())
        diags.error(path + "/" + key, k + " must be a string, got " + brief(*it));
      else
        (k == "jacobian" ? s.solver.jacobian
         : k == "table"  ? s.solver.table
                         : s.solver.linear_solver) = it->get<std::string>();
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
  json j = {{"t_start", s.t_start},
            {"t_final", s.t_final},
            {"state_limit", s.state_limit},
            {"zeno_events", s.zeno_events},
            {"zeno_window", s.zeno_window},
            {"solver", s.solver.method},
            {"rtol", s.solver.rtol},
            {"atol", s.solver.atol},
            {"max_step", s.solver.max_step},
            {"initial_step", s.solver.initial_step},
            {"max_steps", s.effective_max_steps()},
            {"dt", s.solver.dt},
            {"jacobian", s.solver.jacobian},
            {"linear_solver", s.solver.linear_solver},
            {"table", s.solver.table},
            {"max_order", s.solver.max_order},
            {"stability_limit_detection", s.solver.stability_limit_detection},
            {"max_nonlinear_iters", s.solver.max_nonlinear_iters},
            {"nonlinear_conv_coef", s.solver.nonlinear_conv_coef},
            {"max_error_test_fails", s.solver.max_error_test_fails},
            {"predictor", s.solver.predictor},
            {"profile", s.solver.profile}};
  if (!s.state_atol.empty()) {
    json a = json::object();
    for (const auto& [block, tol] : s.state_atol) a[block] = tol;
    j["state_atol"] = a;
  }
  if (s.output_times.empty())
    j["output_interval"] = s.effective_output_interval();
  else
    j["output_times"] = s.output_times;
  return j;
}

namespace {

// The method, its table, the Jacobian and the linear solver are known names.
void check_solver_names(const SimulationSettings& s, const std::string& path, Diagnostics& diags) {
  bool known = false;
  for (const char* m : kSolverMethods) known = known || s.solver.method == m;
  if (!known)
    diags.error(path + "/solver",
                "unknown solver \"" + s.solver.method + "\" (known: bdf, adams, dirk, erk, rk4, euler)");
  if (!s.solver.table.empty()) {
    const bool dirk = s.solver.method == "dirk", erk = s.solver.method == "erk";
    const std::string t = s.solver.table.rfind("ARKODE_", 0) == 0 ? s.solver.table.substr(7) : s.solver.table;
    bool found = false;
    std::string names;
    if (dirk)
      for (const char* n : kDirkTables) found = found || t == n, names += std::string(names.empty() ? "" : ", ") + n;
    if (erk)
      for (const char* n : kErkTables) found = found || t == n, names += std::string(names.empty() ? "" : ", ") + n;
    if (!dirk && !erk)
      diags.error(path + "/table", "a table is for the dirk and erk solvers, not " + s.solver.method);
    else if (!found)
      diags.error(path + "/table",
                  "unknown " + s.solver.method + " table \"" + s.solver.table + "\" (known: " + names + ")");
  }
  if (s.solver.jacobian != "analytic" && s.solver.jacobian != "dq")
    diags.error(path + "/jacobian", "unknown jacobian \"" + s.solver.jacobian + "\" (known: analytic, dq)");
  if (s.solver.linear_solver != "auto" && s.solver.linear_solver != "dense" && s.solver.linear_solver != "klu")
    diags.error(path + "/linear_solver",
                "unknown linear_solver \"" + s.solver.linear_solver + "\" (known: auto, dense, klu)");
  else if (s.solver.linear_solver == "klu" && s.solver.jacobian == "dq")
    diags.error(path + "/linear_solver",
                "linear_solver klu needs jacobian analytic (CVODE differences only dense matrices)");
}

// The tuning options, each for the methods it applies to (0 / false: the default).
void check_tuning_options(const SimulationSettings& s, const std::string& path, Diagnostics& diags) {
  const SolverSettings& v = s.solver;
  const std::string& m = v.method;
  const bool cvode = m == "bdf" || m == "adams", implicit = cvode || m == "dirk";
  auto only = [&](const char* key, bool given, bool applies, const char* methods) {
    if (given && !applies) diags.error(path + "/" + key, std::string(key) + " is for " + methods + ", not " + m);
    return given && applies;
  };
  const int top = m == "adams" ? 12 : 5;
  if (only("max_order", v.max_order != 0, cvode, "bdf and adams") && (v.max_order < 1 || v.max_order > top))
    diags.error(path + "/max_order",
                m + "'s max_order is from 1 to " + std::to_string(top) + ", got " + std::to_string(v.max_order));
  only("stability_limit_detection", v.stability_limit_detection, m == "bdf", "bdf");
  only("profile", v.profile, !v.is_fixed_step(), "bdf, adams, dirk and erk");
  if (only("max_nonlinear_iters", v.max_nonlinear_iters != 0, implicit, "bdf, adams and dirk") &&
      v.max_nonlinear_iters < 1)
    diags.error(path + "/max_nonlinear_iters",
                "max_nonlinear_iters must be >= 1, got " + std::to_string(v.max_nonlinear_iters));
  if (only("nonlinear_conv_coef", v.nonlinear_conv_coef != 0, implicit, "bdf, adams and dirk") &&
      !(v.nonlinear_conv_coef > 0 && std::isfinite(v.nonlinear_conv_coef)))
    diags.error(path + "/nonlinear_conv_coef",
                "nonlinear_conv_coef must be a finite number > 0, got " + fmt_number(v.nonlinear_conv_coef));
  if (only("max_error_test_fails", v.max_error_test_fails != 0, !v.is_fixed_step(), "bdf, adams, dirk and erk") &&
      v.max_error_test_fails < 1)
    diags.error(path + "/max_error_test_fails",
                "max_error_test_fails must be >= 1, got " + std::to_string(v.max_error_test_fails));
  if (only("predictor", v.predictor != 0, m == "dirk", "dirk") && (v.predictor < 0 || v.predictor > 3))
    diags.error(path + "/predictor",
                "predictor is 0 (trivial), 1 (maximum order), 2 (variable order) or 3 (cutoff), got " +
                    std::to_string(v.predictor));
}

// Every number finite (inf passes "> 0" and would silently mean "no limit"), then in range.
// False when one is not finite: the time checks below need finite numbers.
bool check_numbers(const SimulationSettings& s, const std::string& path, Diagnostics& diags) {
  auto positive = [&](const char* key, double v) {
    if (!(v > 0)) diags.error(path + "/" + key, std::string(key) + " must be > 0, got " + fmt_number(v));
  };
  auto nonnegative = [&](const char* key, double v) {
    if (!(v >= 0)) diags.error(path + "/" + key, std::string(key) + " must be >= 0, got " + fmt_number(v));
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
  if (!finite) return false;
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
    diags.error(path + "/max_steps", "max_steps must be > 0, got " + std::to_string(s.solver.max_steps));
  return true;
}

// The output times: finite, inside [t_start, t_final], increasing, not too many rows.
void check_output_times(const SimulationSettings& s, const std::string& path, double span, Diagnostics& diags) {
  for (std::size_t i = 0; i < s.output_times.size(); ++i) {
    const double ti = s.output_times[i];
    const std::string at = path + "/output_times/" + std::to_string(i);
    if (!std::isfinite(ti)) {
      diags.error(at, "output time " + fmt_number(ti) + " is not finite");
      break;
    }
    if (ti < s.t_start || ti > s.t_final) {
      diags.error(at, "output time " + fmt_number(ti) + " is outside [t_start, t_final] = [" + fmt_number(s.t_start) +
                          ", " + fmt_number(s.t_final) + "]");
      break;
    }
    if (i > 0 && !(ti > s.output_times[i - 1])) {
      diags.error(at,
                  "output times must increase: " + fmt_number(ti) + " follows " + fmt_number(s.output_times[i - 1]));
      break;
    }
  }
  if (s.output_times.size() > 100'000'000) diags.error(path + "/output_times", "more than 1e8 output times");
  if (span > 0 && s.output_interval > 0 && span / s.output_interval > 1e8)
    diags.error(path + "/output_interval",
                "output_interval " + fmt_number(s.output_interval) + " gives more than 1e8 rows");
}

// A fixed step: not too many steps, not larger than the span, resolvable by the time.
void check_fixed_step(const SimulationSettings& s, const std::string& path, double span, Diagnostics& diags) {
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

}  // namespace

void check_simulation_settings(const SimulationSettings& s, const std::string& path, Diagnostics& diags) {
  check_solver_names(s, path, diags);
  check_tuning_options(s, path, diags);
  if (!check_numbers(s, path, diags)) return;
  if (!(s.t_final > s.t_start))
    diags.error(path + "/t_final", "t_final must be > t_start, got t_start = " + fmt_number(s.t_start) +
                                       ", t_final = " + fmt_number(s.t_final));
  const double span = s.t_final - s.t_start;
  if (!std::isfinite(span)) {
    diags.error(path + "/t_final", "t_final - t_start = " + fmt_number(span) + " is not a finite time span");
    return;
  }
  check_output_times(s, path, span, diags);
  check_fixed_step(s, path, span, diags);
}

}  // namespace blocksim
