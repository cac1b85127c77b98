#include "framework/sweep/sweep_spec.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <set>

#include "framework/core/json_path.hpp"
#include "framework/loader/parse_diagram.hpp"
#include "framework/core/params.hpp"
#include "framework/sweep/random_stream.hpp"

namespace blocksim {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

constexpr long kMaxAxisValues = 1'000'000;

bool finite_number(const json& j) { return j.is_number() && std::isfinite(j.get<double>()); }

// {"from": A, "to": B, "num": N}: N evenly spaced values, the last exactly B.
bool read_range(const json& j, const JsonPath& at, std::vector<double>& out, Diagnostics& diags) {
  check_keys(j, at, {"from", "to", "num"}, "range", diags);
  for (const char* k : {"from", "to", "num"})
    if (!j.contains(k) || !finite_number(j[k])) {
      diags.error(at / k, std::string("a range needs \"") + k + "\", a finite number");
      return false;
    }
  const double from = j["from"].get<double>(), to = j["to"].get<double>(), n = j["num"].get<double>();
  if (n < 1 || n > kMaxAxisValues || n != std::floor(n)) {
    diags.error(at / "num",
                "must be a whole number from 1 to " + std::to_string(kMaxAxisValues) + ", got " + fmt_number(n));
    return false;
  }
  if (!std::isfinite(to - from)) {  // {"from": -1e308, "to": 1e308}: the values would be inf and NaN
    diags.error(at, "the range from " + fmt_number(from) + " to " + fmt_number(to) + " is wider than a double holds");
    return false;
  }
  const long num = static_cast<long>(n);
  for (long k = 0; k < num; ++k)
    out.push_back(
        num == 1 ? from
                 : (k == num - 1 ? to : from + (to - from) * static_cast<double>(k) / static_cast<double>(num - 1)));
  return true;
}

// A grid axis's values: a list of numbers, a range, or a list of texts (a text axis).
bool read_values(const json& j, const JsonPath& at, SweepAxis& a, Diagnostics& diags) {
  if (j.is_object()) return read_range(j, at, a.values, diags);
  if (!j.is_array() || j.empty()) {
    diags.error(at, "expected a non-empty list of numbers or of texts, or a range {\"from\", \"to\", \"num\"}, got " +
                        brief(j));
    return false;
  }
  if (j.size() > static_cast<std::size_t>(kMaxAxisValues)) {
    diags.error(at, "has " + std::to_string(j.size()) + " values; at most " + std::to_string(kMaxAxisValues));
    return false;
  }
  const bool text = j[0].is_string();  // the first value decides what the others must be
  for (std::size_t i = 0; i < j.size(); ++i) {
    if (text) {
      if (!j[i].is_string() || j[i].get<std::string>().empty()) {
        diags.error(at / i, "expected a non-empty text like the axis's first value " + brief(j[0]) + ", got " +
                                brief(j[i]) + " (an axis lists numbers or texts, not both)");
        return false;
      }
      const std::string v = j[i].get<std::string>();
      if (const std::string bad = describe_control_character(v); !bad.empty()) {
        diags.error(at / i, "the value \"" + safe_snippet(v, 40) + "\" contains " + bad +
                                " (values are summary fields and plot labels)");
        return false;
      }
      if (std::find(a.labels.begin(), a.labels.end(), v) != a.labels.end()) {
        diags.error(at / i, "the value \"" + v + "\" is listed twice");
        return false;
      }
      a.labels.push_back(v);
      a.values.push_back(static_cast<double>(i));
    } else {
      if (!finite_number(j[i])) {
        diags.error(at / i, "expected a finite number, got " + brief(j[i]) +
                                (j[i].is_string() ? " (an axis lists numbers or texts, not both)" : ""));
        return false;
      }
      a.values.push_back(j[i].get<double>());
    }
  }
  return true;
}

bool read_distribution(const json& j, const JsonPath& at, SweepAxis& a, Diagnostics& diags) {
  static const std::vector<std::pair<std::string, Distribution>> kinds = {
      {"uniform", Distribution::uniform}, {"normal", Distribution::normal}, {"lognormal", Distribution::lognormal}};
  int found = 0;
  for (const auto& [k, d] : kinds) {
    if (!j.contains(k)) continue;
    ++found;
    a.dist = d;
    const json& v = j[k];
    const JsonPath p = at / k;
    double x = 0, y = 0;
    if (v.is_array() && v.size() == 2 && finite_number(v[0]) && finite_number(v[1])) {
      x = v[0].get<double>();
      y = v[1].get<double>();
    } else if (v.is_object() && d != Distribution::uniform) {
      const char* k1 = d == Distribution::normal ? "mean" : "mu";
      const char* k2 = d == Distribution::normal ? "std" : "sigma";
      check_keys(v, p, {k1, k2}, "distribution", diags);
      if (!v.contains(k1) || !v.contains(k2) || !finite_number(v[k1]) || !finite_number(v[k2])) {
        diags.error(p, std::string("needs \"") + k1 + "\" and \"" + k2 + "\", finite numbers");
        return false;
      }
      x = v[k1].get<double>();
      y = v[k2].get<double>();
    } else {
      diags.error(p,
                  std::string(d == Distribution::uniform  ? "expected [low, high]"
                              : d == Distribution::normal ? "expected [mean, std] or {\"mean\", \"std\"}"
                                                          : "expected [mu, sigma] or {\"mu\", \"sigma\"} (of log x)") +
                      ", got " + brief(v));
      return false;
    }
    if (d == Distribution::uniform && !(x < y)) {
      diags.error(p, "low must be below high, got [" + fmt_number(x) + ", " + fmt_number(y) + "]");
      return false;
    }
    if (d != Distribution::uniform && !(y >= 0)) {
      diags.error(p, "the spread (std / sigma) must be >= 0, got " + fmt_number(y));
      return false;
    }
    a.a = x;
    a.b = y;
  }
  if (found != 1) {
    diags.error(at, found == 0
                        ? "a random axis needs its distribution: \"uniform\": [low, high], \"normal\": [mean, std] "
                          "or \"lognormal\": [mu, sigma]"
                        : "give one distribution, not several");
    return false;
  }
  return true;
}

bool read_targets(const json& j, const JsonPath& at, SweepAxis& a, Diagnostics& diags) {
  if (!j.is_object() || j.empty()) {
    diags.error(at, "expected an object {\"block.param\": {\"offset\": A, \"scale\": B}, ...}, got " + brief(j));
    return false;
  }
  for (const auto& [param, t] : j.items()) {
    const JsonPath p = at / param;
    SweepTarget st{param, 0.0, 1.0};
    if (!t.is_object()) {
      diags.error(p, "expected {\"offset\": A, \"scale\": B} (the parameter is A + B * value), got " + brief(t));
      return false;
    }
    check_keys(t, p, {"offset", "scale"}, "target", diags);
    for (const char* k : {"offset", "scale"})
      if (t.contains(k)) {
        if (!finite_number(t[k])) {
          diags.error(p / k, "expected a finite number, got " + brief(t[k]));
          return false;
        }
        (std::string(k) == "offset" ? st.offset : st.scale) = t[k].get<double>();
      }
    a.targets.push_back(st);
  }
  return true;
}

// One axis, from its long form {"name", "param" | "set", "values" | distribution} or from
// the short form "param": values-or-distribution.
bool read_axis(const std::string& key, const json& j, const JsonPath& at, bool random, SweepAxis& a,
               Diagnostics& diags) {
  a.random = random;
  a.where = at.str();
  const bool long_form = j.is_object() && (j.contains("param") || j.contains("set") || j.contains("name"));
  if (!long_form) {
    if (key.empty()) {
      diags.error(
          at, "an axis needs \"param\" (or \"set\") and its " + std::string(random ? "distribution" : "\"values\""));
      return false;
    }
    a.name = key;
    a.targets.push_back({key, 0.0, 1.0});
    return random ? read_distribution(j, at, a, diags) : read_values(j, at, a, diags);
  }
  std::vector<std::string> known = {"name", "param", "set"};
  if (random)
    known.insert(known.end(), {"uniform", "normal", "lognormal"});
  else
    known.push_back("values");
  check_keys(j, at, known, "axis", diags);
  if (j.contains("param") == j.contains("set")) {
    diags.error(
        at, "give \"param\" (one parameter) or \"set\" (several, each offset + scale * value), not both or neither");
    return false;
  }
  if (j.contains("param")) {
    if (!j["param"].is_string() || j["param"].get<std::string>().empty()) {
      diags.error(at / "param", "expected a name like \"plant.m2\", got " + brief(j["param"]));
      return false;
    }
    a.targets.push_back({j["param"].get<std::string>(), 0.0, 1.0});
  } else if (!read_targets(j["set"], at / "set", a, diags)) {
    return false;
  }
  if (j.contains("name") && (!j["name"].is_string() || j["name"].get<std::string>().empty())) {
    diags.error(at / "name", "expected a non-empty string, got " + brief(j["name"]));
    return false;
  }
  a.name = j.contains("name") ? j["name"].get<std::string>() : !key.empty() ? key : a.targets.front().param;
  if (random) return read_distribution(j, at, a, diags);
  if (!j.contains("values")) {
    diags.error(at, "a grid axis needs \"values\": a list or {\"from\", \"to\", \"num\"}");
    return false;
  }
  return read_values(j["values"], at / "values", a, diags);
}

void read_axes(const json& j, const JsonPath& at, bool random, std::vector<SweepAxis>& out, Diagnostics& diags) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) {
      SweepAxis a;
      if (read_axis(k, v, at / k, random, a, diags)) out.push_back(std::move(a));
    }
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) {
      SweepAxis a;
      if (!j[i].is_object()) {
        diags.error(at / i, "expected an axis object, got " + brief(j[i]));
        continue;
      }
      if (read_axis("", j[i], at / i, random, a, diags)) out.push_back(std::move(a));
    }
  } else {
    diags.error(at, "expected an object {\"block.param\": ...} or a list of axes, got " + brief(j));
  }
}

const std::vector<std::pair<std::string, MetricKind>>& metric_kinds() {
  static const std::vector<std::pair<std::string, MetricKind>> k = {
      {"max_abs", MetricKind::max_abs},   {"max", MetricKind::max},
      {"min", MetricKind::min},           {"mean", MetricKind::mean},
      {"rms", MetricKind::rms},           {"at", MetricKind::at},
      {"final", MetricKind::final_value}, {"settling_time", MetricKind::settling_time}};
  return k;
}

bool read_metric(const std::string& key, const json& j, const JsonPath& at, MetricSpec& m, Diagnostics& diags) {
  m.where = at.str();
  if (!j.is_object()) {
    diags.error(at, "expected a metric object {\"kind\", \"signal\", ...}, got " + brief(j));
    return false;
  }
  check_keys(j, at, {"name", "kind", "signal", "window", "time", "band", "target"}, "metric", diags);
  if (key.empty() && !(j.contains("name") && j["name"].is_string() && !j["name"].get<std::string>().empty())) {
    diags.error(at, "a metric needs \"name\" (its column in the summary)");
    return false;
  }
  m.name = key.empty() ? j["name"].get<std::string>() : key;
  std::string kinds;
  for (const auto& [n, k] : metric_kinds()) kinds += (kinds.empty() ? "" : ", ") + n;
  bool kind_ok = false;
  if (j.contains("kind") && j["kind"].is_string())
    for (const auto& [n, k] : metric_kinds())
      if (j["kind"].get<std::string>() == n) {
        m.kind = k;
        kind_ok = true;
      }
  if (!kind_ok) {
    diags.error(at / "kind",
                "expected one of " + kinds + ", got " + (j.contains("kind") ? brief(j["kind"]) : "nothing"));
    return false;
  }
  std::string b, p;
  if (!j.contains("signal") || !j["signal"].is_string() ||
      !split_port_ref(j["signal"].get<std::string>().substr(0, j["signal"].get<std::string>().find('[')), b, p)) {
    diags.error(at / "signal", "expected \"block.port\" or \"block.port[i]\", got " +
                                   (j.contains("signal") ? brief(j["signal"]) : std::string("nothing")));
    return false;
  }
  m.signal = j["signal"].get<std::string>();
  if (j.contains("window")) {
    const json& w = j["window"];
    if (!w.is_array() || w.size() != 2 || !w[0].is_number() || !w[1].is_number() ||
        !(w[0].get<double>() <= w[1].get<double>())) {
      diags.error(at / "window", "expected [from, to] with from <= to, got " + brief(w));
      return false;
    }
    m.from = w[0].get<double>();
    m.to = w[1].get<double>();
  }
  auto number = [&](const char* k, double& v, bool required) {
    if (!j.contains(k)) {
      if (required)
        diags.error(at, std::string("a metric of kind \"") + metric_kind_name(m.kind) + "\" needs \"" + k + "\"");
      return !required;
    }
    if (!finite_number(j[k])) {
      diags.error(at / k, "expected a finite number, got " + brief(j[k]));
      return false;
    }
    v = j[k].get<double>();
    return true;
  };
  if (m.kind == MetricKind::at && !number("time", m.time, true)) return false;
  if (m.kind == MetricKind::settling_time) {
    if (!number("band", m.band, true) || !number("target", m.target, false)) return false;
    if (!(m.band > 0)) {
      diags.error(at / "band", "must be > 0, got " + fmt_number(m.band));
      return false;
    }
  }
  for (const char* k : {"time", "band", "target"})
    if (j.contains(k) && !((std::string(k) == "time" && m.kind == MetricKind::at) ||
                           (std::string(k) != "time" && m.kind == MetricKind::settling_time)))
      diags.error(at / k,
                  std::string("\"") + k + "\" means nothing to a metric of kind \"" + metric_kind_name(m.kind) + "\"");
  return true;
}

}  // namespace

json axis_value_json(double v) {
  // A whole number as a JSON integer, so that settings and parameters that must be whole
  // numbers (max_steps, a size) take it.
  if (v == std::floor(v) && std::abs(v) < 9.0e15) return json(static_cast<std::int64_t>(v));
  return json(v);
}

json SweepAxis::value_json(const SweepTarget& t, double v) const {
  if (text()) return labels.at(static_cast<std::size_t>(v));
  return axis_value_json(t.offset + t.scale * v);
}

std::string SweepAxis::value_text(double v) const {
  if (text()) return labels.at(static_cast<std::size_t>(v));
  if (std::isnan(v)) return "";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);  // the shortest that reads back
}

const char* metric_kind_name(MetricKind k) {
  for (const auto& [n, kind] : metric_kinds())
    if (kind == k) return n.c_str();
  return "?";
}

long SweepSpec::grid_points() const {
  long n = 1;
  for (const auto& a : grid) n *= static_cast<long>(a.values.size());
  return n;
}

long SweepSpec::total_runs() const { return grid_points() * samples; }

std::vector<double> SweepSpec::values(long run) const {
  std::vector<double> v(grid.size() + random.size());
  long g = run / samples;
  for (std::size_t k = grid.size(); k-- > 0;) {  // the last axis varies fastest
    const long n = static_cast<long>(grid[k].values.size());
    v[k] = grid[k].values[static_cast<std::size_t>(g % n)];
    g /= n;
  }
  for (std::size_t k = 0; k < random.size(); ++k) {
    const SweepAxis& a = random[k];
    RandomStream s(seed, static_cast<std::uint64_t>(run), k);
    double x = 0;
    switch (a.dist) {
      case Distribution::uniform:
        x = a.a + (a.b - a.a) * s.uniform();
        break;
      case Distribution::normal:
        x = a.a + a.b * s.normal();
        break;
      case Distribution::lognormal:
        x = std::exp(a.a + a.b * s.normal());
        break;
    }
    v[grid.size() + k] = x;
  }
  return v;
}

std::vector<ValueOverride> SweepSpec::overrides(long run) const {
  std::vector<ValueOverride> o = set;
  const std::vector<double> v = values(run);
  std::size_t k = 0;
  for (const auto* axes : {&grid, &random})
    for (const auto& a : *axes) {
      for (const auto& t : a.targets) o.push_back({t.param, a.value_json(t, v[k])});
      ++k;
    }
  return o;
}

json SweepSpec::to_json() const {
  json j = {{"blocksim_sweep", kSweepFormatVersion}};
  if (!diagram.empty()) j["diagram"] = diagram;
  json s = json::object();
  for (const auto& o : set) s[o.name] = o.value;
  j["set"] = s;
  auto axis_json = [](const SweepAxis& a) {
    json x = {{"name", a.name}};
    json t = json::object();
    for (const auto& tg : a.targets) t[tg.param] = {{"offset", tg.offset}, {"scale", tg.scale}};
    x["set"] = t;
    if (a.text())
      x["values"] = a.labels;
    else if (!a.random)
      x["values"] = a.values;
    else {
      const char* d = a.dist == Distribution::uniform  ? "uniform"
                      : a.dist == Distribution::normal ? "normal"
                                                       : "lognormal";
      x[d] = {a.a, a.b};
    }
    return x;
  };
  j["grid"] = json::array();
  for (const auto& a : grid) j["grid"].push_back(axis_json(a));
  j["random"] = json::array();
  for (const auto& a : random) j["random"].push_back(axis_json(a));
  j["samples"] = samples;
  j["seed"] = seed;
  j["metrics"] = json::array();
  for (const auto& m : metrics) {
    json x = {{"name", m.name}, {"kind", metric_kind_name(m.kind)}, {"signal", m.signal}};
    if (std::isfinite(m.from) || std::isfinite(m.to))
      x["window"] = {std::isfinite(m.from) ? json(m.from) : json(nullptr),
                     std::isfinite(m.to) ? json(m.to) : json(nullptr)};
    if (m.kind == MetricKind::at) x["time"] = m.time;
    if (m.kind == MetricKind::settling_time) {
      x["band"] = m.band;
      x["target"] = m.target;
    }
    j["metrics"].push_back(x);
  }
  j["keep"] = keep_signals ? "signals" : "summary";
  if (keep_signals) j["formats"] = formats;
  return j;
}

SweepSpec parse_sweep_spec(const json& j, const std::string& file, Diagnostics& diags) {
  SweepSpec s;
  s.file = file;
  if (!j.is_object()) {
    diags.error("", "a sweep spec is a JSON object (with \"grid\", \"random\", \"metrics\", ...), got " + brief(j));
    return s;
  }
  check_keys(j, JsonPath(),
             {"blocksim_sweep", "description", "diagram", "set", "grid", "random", "samples", "seed", "metrics", "keep",
              "formats"},
             "sweep spec", diags);
  if (j.contains("blocksim_sweep") && j["blocksim_sweep"] != kSweepFormatVersion)
    diags.error("/blocksim_sweep", "this blocksim reads sweep specs of version " + std::to_string(kSweepFormatVersion) +
                                       ", got " + brief(j["blocksim_sweep"]));
  if (j.contains("description") && !j["description"].is_string())
    diags.error("/description", "expected a string, got " + brief(j["description"]));
  if (j.contains("diagram")) {
    if (!j["diagram"].is_string() || j["diagram"].get<std::string>().empty())
      diags.error("/diagram", "expected the diagram file's path (relative to this file), got " + brief(j["diagram"]));
    else
      s.diagram = j["diagram"].get<std::string>();
  }
  if (j.contains("set")) {
    if (!j["set"].is_object())
      diags.error("/set", "expected an object {\"block.param\": value, ...}, got " + brief(j["set"]));
    else
      for (const auto& [k, v] : j["set"].items()) s.set.push_back({k, v});
  }
  if (j.contains("grid")) read_axes(j["grid"], JsonPath() / "grid", false, s.grid, diags);
  if (j.contains("random")) read_axes(j["random"], JsonPath() / "random", true, s.random, diags);
  if (j.contains("samples")) {
    const json& n = j["samples"];
    if (!n.is_number_integer() || n.get<long long>() < 1 || n.get<long long>() > kMaxSweepRuns)
      diags.error("/samples",
                  "expected a whole number from 1 to " + std::to_string(kMaxSweepRuns) + ", got " + brief(n));
    else {
      s.samples = n.get<long>();
      s.samples_given = true;
    }
  }
  if (j.contains("seed")) {
    const json& n = j["seed"];
    if (!n.is_number_unsigned())
      diags.error("/seed", "expected a whole number >= 0, got " + brief(n));
    else
      s.seed = n.get<std::uint64_t>();
  }
  if (j.contains("metrics")) {
    const json& m = j["metrics"];
    if (m.is_object()) {
      for (const auto& [k, v] : m.items()) {
        MetricSpec ms;
        if (read_metric(k, v, JsonPath() / "metrics" / k, ms, diags)) s.metrics.push_back(ms);
      }
    } else if (m.is_array()) {
      for (std::size_t i = 0; i < m.size(); ++i) {
        MetricSpec ms;
        if (read_metric("", m[i], JsonPath() / "metrics" / i, ms, diags)) s.metrics.push_back(ms);
      }
    } else {
      diags.error("/metrics", "expected an object {\"name\": {\"kind\", \"signal\"}} or a list, got " + brief(m));
    }
  }
  if (j.contains("keep")) {
    if (j["keep"] == "signals")
      s.keep_signals = true;
    else if (j["keep"] != "summary")
      diags.error("/keep",
                  "expected \"summary\" (one row per run) or \"signals\" (and every run's results folder), got " +
                      brief(j["keep"]));
  }
  if (j.contains("formats")) {
    const json& f = j["formats"];
    if (!f.is_array() || f.empty())
      diags.error("/formats", "expected a list of formats (csv, hdf5, mat), got " + brief(f));
    else
      for (std::size_t i = 0; i < f.size(); ++i) {
        if (f[i] != "csv" && f[i] != "hdf5" && f[i] != "mat")
          diags.error(JsonPath() / "formats" / i, "expected csv, hdf5 or mat, got " + brief(f[i]));
        else
          s.formats.push_back(f[i].get<std::string>());
      }
    if (!s.keep_signals && !s.formats.empty())
      diags.error("/formats", "formats are those of every run's files: they need \"keep\": \"signals\"");
  }
  return s;
}

SweepSpec read_sweep_spec(const std::string& path, Diagnostics& diags) {
  std::string text;
  if (!read_text_file(path, text, diags, "sweep spec")) return {};
  json j;
  if (!parse_json_text(text, j, diags)) return {};
  SweepSpec s = parse_sweep_spec(j, path, diags);
  std::error_code ec;
  s.dir = fs::absolute(path, ec).lexically_normal().parent_path();
  return s;
}

namespace {

double option_number(const std::string& text, const std::string& arg, const char* option) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(v))
    throw InputError(std::string(option) + " " + arg + ": \"" + text + "\" is not a finite number");
  return v;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const auto p = s.find(sep, start);
    out.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) return out;
    start = p + 1;
  }
}

std::pair<std::string, std::string> name_value(const std::string& arg, const char* option, const char* form) {
  const auto eq = arg.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == arg.size())
    throw InputError(std::string(option) + " " + arg + ": expected " + form);
  return {arg.substr(0, eq), arg.substr(eq + 1)};
}

}  // namespace

SweepAxis parse_grid_option(const std::string& arg) {
  const auto [name, v] = name_value(arg, "--grid", "NAME=V1,V2,... or NAME=FROM:TO:NUM");
  SweepAxis a;
  a.name = name;
  a.targets.push_back({name, 0.0, 1.0});
  a.where = "--grid " + arg;
  const auto is_number = [](const std::string& p) {
    try {
      option_number(p, "", "");
      return true;
    } catch (const InputError&) {
      return false;
    }
  };
  const auto items = split(v, ',');
  const auto parts = split(v, ':');
  const bool numbers = std::all_of(items.begin(), items.end(), is_number);
  const bool range = items.size() == 1 && parts.size() > 1 && std::all_of(parts.begin(), parts.end(), is_number);
  if (!numbers && !range) {  // a text axis: every value taken as it is
    const auto number = std::find_if(items.begin(), items.end(), is_number);
    if (number != items.end())
      throw InputError("--grid " + arg + ": the values mix numbers and texts (\"" +
                       *std::find_if_not(items.begin(), items.end(), is_number) + "\" is not a finite number, \"" +
                       *number + "\" is); an axis lists numbers (V1,V2,... or FROM:TO:NUM) or texts (bdf,adams)");
    Diagnostics d;
    read_values(json(items), JsonPath::raw("--grid"), a, d);
    if (!d.empty()) throw InputError("--grid " + arg + ": " + d.items().front().message);
    return a;
  }
  if (range) {
    if (parts.size() != 3) throw InputError("--grid " + arg + ": a range is FROM:TO:NUM");
    Diagnostics d;
    read_range({{"from", option_number(parts[0], arg, "--grid")},
                {"to", option_number(parts[1], arg, "--grid")},
                {"num", option_number(parts[2], arg, "--grid")}},
               JsonPath::raw("--grid"), a.values, d);
    if (!d.empty()) throw InputError("--grid " + arg + ": " + d.items().front().message);
  } else {
    for (const auto& p : items) a.values.push_back(option_number(p, arg, "--grid"));
  }
  return a;
}

MetricSpec parse_metric_option(const std::string& arg) {
  const char* form = "NAME=KIND:SIGNAL[,window=FROM:TO][,time=T][,band=B][,target=X]";
  const auto [name, v] = name_value(arg, "--metric", form);
  const auto parts = split(v, ',');
  const auto kind_signal = split(parts.front(), ':');
  if (kind_signal.size() != 2) throw InputError("--metric " + arg + ": expected " + form);
  json j = {{"kind", kind_signal[0]}, {"signal", kind_signal[1]}};
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const auto [key, value] = name_value(parts[i], "--metric", form);
    if (key == "window") {
      const auto w = split(value, ':');
      if (w.size() != 2) throw InputError("--metric " + arg + ": a window is window=FROM:TO");
      j["window"] = {option_number(w[0], arg, "--metric"), option_number(w[1], arg, "--metric")};
    } else if (key == "time" || key == "band" || key == "target") {
      j[key] = option_number(value, arg, "--metric");
    } else {
      j[key] = value;  // named as unknown by read_metric
    }
  }
  // The spec's own checks, with the option as the place.
  Diagnostics d;
  MetricSpec m;
  const bool ok = read_metric(name, j, JsonPath::raw("--metric " + arg), m, d);
  if (!ok || !d.empty()) throw InputError("sweep", d);
  return m;
}

SweepAxis parse_random_option(const std::string& arg) {
  const auto [name, v] =
      name_value(arg, "--random", "NAME=uniform:LOW:HIGH, NAME=normal:MEAN:STD or NAME=lognormal:MU:SIGMA");
  const auto parts = split(v, ':');
  if (parts.size() != 3)
    throw InputError("--random " + arg +
                     ": expected DISTRIBUTION:A:B (uniform:LOW:HIGH, normal:MEAN:STD, lognormal:MU:SIGMA)");
  SweepAxis a;
  a.name = name;
  a.targets.push_back({name, 0.0, 1.0});
  a.where = "--random " + arg;
  Diagnostics d;
  read_distribution({{parts[0], {option_number(parts[1], arg, "--random"), option_number(parts[2], arg, "--random")}}},
                    JsonPath::raw("--random"), a, d);
  if (!d.empty()) throw InputError("--random " + arg + ": " + d.items().front().message);
  a.random = true;
  return a;
}

void check_sweep_spec(const SweepSpec& s, Diagnostics& diags) {
  std::set<std::string> names = {"run", "success", "failure", "t_reached", "steps", "rhs_evals", "events"};
  auto unique = [&](const std::string& n, const std::string& where) {
    if (const std::string bad = describe_control_character(n); !bad.empty())
      diags.error(where,
                  "the name \"" + safe_snippet(n, 40) + "\" contains " + bad + " (names are column and plot labels)");
    if (!names.insert(n).second)
      diags.error(where, "the column name \"" + n +
                             "\" is used twice (axes, metrics and the run's own columns: run, "
                             "success, failure, t_reached, steps, rhs_evals, events)");
  };
  std::map<std::string, std::string> set_by;  // parameter -> the axis that sets it
  for (const auto* axes : {&s.grid, &s.random})
    for (const auto& a : *axes) {
      unique(a.name, a.where);
      for (const auto& t : a.targets) {
        if (a.text() && (t.offset != 0.0 || t.scale != 1.0))
          diags.error(a.where, "axis \"" + a.name + "\" lists texts, which set " + t.param +
                                   " as they are: an offset and a scale are for numbers");
        if (a.text()) continue;
        for (double v : a.values)
          if (!std::isfinite(t.offset + t.scale * v)) {
            diags.error(a.where, "axis \"" + a.name + "\" sets " + t.param + " to " + fmt_number(t.offset) + " + " +
                                     fmt_number(t.scale) + " * " + fmt_number(v) + ", which is not a finite number");
            break;
          }
        const auto [it, fresh] = set_by.emplace(t.param, a.name);
        if (!fresh)
          diags.error(a.where, "axis \"" + a.name + "\" sets " + t.param + ", which axis \"" + it->second +
                                   "\" sets already (one of the two would have no effect)");
      }
    }
  for (const auto& m : s.metrics) unique(m.name, m.where);
  if (!s.random.empty() && !s.samples_given)
    diags.error("/samples", "random axes need \"samples\" (or --samples): how many runs each grid point gets");
  long double runs = s.samples;
  for (const auto& a : s.grid) runs *= static_cast<long double>(a.values.size());
  if (runs > kMaxSweepRuns)
    diags.error("", "the sweep has " + fmt_number(static_cast<double>(runs)) + " runs; at most " +
                        std::to_string(kMaxSweepRuns));
  if (s.grid.empty() && s.random.empty())
    diags.error("", "the sweep has no axis: give \"grid\" or \"random\" axes (or --grid / --random)");
}

}  // namespace blocksim
