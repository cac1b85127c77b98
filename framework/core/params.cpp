#include "framework/core/params.hpp"

#include "framework/core/json_path.hpp"

#include <cmath>
#include <sstream>

namespace blocksim {

using nlohmann::json;

const char* to_string(ParamType t) {
  switch (t) {
    case ParamType::Number:
      return "number";
    case ParamType::Integer:
      return "integer";
    case ParamType::Bool:
      return "bool";
    case ParamType::String:
      return "string";
    case ParamType::Vector:
      return "vector";
    case ParamType::Matrix:
      return "matrix";
    case ParamType::Object:
      return "object";
    case ParamType::Json:
      return "JSON";
  }
  return "?";
}

std::string fmt_number(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

std::string brief(const json& j) {
  std::string s = j.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

ParamSpec ParamSpec::number(std::string name, std::optional<double> def, std::string doc) {
  ParamSpec s;
  s.name = std::move(name);
  s.type = ParamType::Number;
  if (def) s.default_value = *def;
  s.description = std::move(doc);
  return s;
}
ParamSpec ParamSpec::integer(std::string name, std::optional<long> def, std::string doc) {
  ParamSpec s = number(std::move(name), std::nullopt, std::move(doc));
  s.type = ParamType::Integer;
  if (def) s.default_value = *def;
  return s;
}
ParamSpec ParamSpec::boolean(std::string name, bool def, std::string doc) {
  ParamSpec s = number(std::move(name), std::nullopt, std::move(doc));
  s.type = ParamType::Bool;
  s.default_value = def;
  return s;
}
ParamSpec ParamSpec::string(std::string name, std::optional<std::string> def, std::vector<std::string> choices,
                            std::string doc) {
  ParamSpec s = number(std::move(name), std::nullopt, std::move(doc));
  s.type = ParamType::String;
  if (def) s.default_value = *def;
  s.choices = std::move(choices);
  return s;
}
ParamSpec ParamSpec::vector(std::string name, std::optional<json> def, std::string doc) {
  ParamSpec s = number(std::move(name), std::nullopt, std::move(doc));
  s.type = ParamType::Vector;
  s.default_value = std::move(def);
  return s;
}
ParamSpec ParamSpec::matrix(std::string name, std::optional<json> def, std::string doc) {
  ParamSpec s = vector(std::move(name), std::move(def), std::move(doc));
  s.type = ParamType::Matrix;
  return s;
}
ParamSpec ParamSpec::any(std::string name, std::optional<json> def, json schema, std::string doc) {
  ParamSpec s = number(std::move(name), std::nullopt, std::move(doc));
  s.type = ParamType::Json;
  s.default_value = std::move(def);
  s.json_schema = std::move(schema);
  return s;
}
ParamSpec ParamSpec::object(std::string name, json def, std::string doc) {
  ParamSpec s = number(std::move(name), std::nullopt, std::move(doc));
  s.type = ParamType::Object;
  s.default_value = std::move(def);
  return s;
}

std::string ParamSpec::describe_type() const {
  std::string out = to_string(type);
  if (!choices.empty()) {
    out += " (";
    for (std::size_t i = 0; i < choices.size(); ++i) out += (i ? "|" : "") + choices[i];
    out += ")";
  }
  if (min && max) {
    out += std::string(" in ") + (min_exclusive ? "(" : "[") + fmt_number(*min) + ", " + fmt_number(*max) +
           (max_exclusive ? ")" : "]");
  } else if (min) {
    out += std::string(min_exclusive ? " > " : " >= ") + fmt_number(*min);
  } else if (max) {
    out += std::string(max_exclusive ? " < " : " <= ") + fmt_number(*max);
  }
  return out;
}

namespace {

std::string range_text(const ParamSpec& s) {
  if (s.min && s.max)
    return std::string("in ") + (s.min_exclusive ? "(" : "[") + fmt_number(*s.min) + ", " + fmt_number(*s.max) +
           (s.max_exclusive ? ")" : "]");
  if (s.min) return std::string(s.min_exclusive ? "> " : ">= ") + fmt_number(*s.min);
  return std::string(s.max_exclusive ? "< " : "<= ") + fmt_number(*s.max);
}

bool in_range(const ParamSpec& s, double v) {
  if (s.min && (s.min_exclusive ? !(v > *s.min) : !(v >= *s.min))) return false;
  if (s.max && (s.max_exclusive ? !(v < *s.max) : !(v <= *s.max))) return false;
  return true;
}

// Checks one number; `where` is the JSON path of the value.
bool check_number(const ParamSpec& s, const json& v, const std::string& where, bool integer, Diagnostics& diags) {
  if (!v.is_number()) {
    diags.error(where,
                "parameter " + s.name + " must be a " + (integer ? "whole number" : "number") + ", got " + brief(v));
    return false;
  }
  const double x = v.get<double>();
  if (!std::isfinite(x)) {
    diags.error(where, "parameter " + s.name + " must be finite, got " + brief(v));
    return false;
  }
  if (integer && !v.is_number_integer() && std::floor(x) != x) {
    diags.error(where, "parameter " + s.name + " must be a whole number, got " + brief(v));
    return false;
  }
  if (!in_range(s, x)) {
    diags.error(where, "parameter " + s.name + " must be " + range_text(s) + ", got " + fmt_number(x));
    return false;
  }
  return true;
}

bool check_value(const ParamSpec& s, const json& v, const std::string& where, Diagnostics& diags) {
  switch (s.type) {
    case ParamType::Number:
      return check_number(s, v, where, false, diags);
    case ParamType::Integer:
      return check_number(s, v, where, true, diags);
    case ParamType::Bool:
      if (!v.is_boolean()) {
        diags.error(where, "parameter " + s.name + " must be true or false, got " + brief(v));
        return false;
      }
      return true;
    case ParamType::String: {
      if (!v.is_string()) {
        diags.error(where, "parameter " + s.name + " must be a string, got " + brief(v));
        return false;
      }
      if (s.choices.empty()) return true;
      for (const auto& c : s.choices)
        if (c == v.get<std::string>()) return true;
      std::string list;
      for (const auto& c : s.choices) list += (list.empty() ? "" : ", ") + ("\"" + c + "\"");
      diags.error(where, "parameter " + s.name + " must be one of " + list + ", got " + brief(v));
      return false;
    }
    case ParamType::Vector: {
      if (v.is_number()) return check_number(s, v, where, false, diags);
      if (!v.is_array() || v.empty()) {
        diags.error(where,
                    "parameter " + s.name + " must be a number or a non-empty array of numbers, got " + brief(v));
        return false;
      }
      if (v.size() > kMaxParamElements) {
        diags.error(where, "parameter " + s.name + " has " + std::to_string(v.size()) +
                               " elements, more than the limit of " + std::to_string(kMaxParamElements));
        return false;
      }
      bool ok = true;
      for (std::size_t i = 0; i < v.size(); ++i)
        ok = check_number(s, v[i], where + "/" + std::to_string(i), false, diags) && ok;
      return ok;
    }
    case ParamType::Matrix: {
      if (v.is_number()) return check_number(s, v, where, false, diags);
      if (!v.is_array() || v.empty()) {
        diags.error(where, "parameter " + s.name + " must be a number or an array of rows (arrays of numbers), got " +
                               brief(v));
        return false;
      }
      bool ok = true;
      std::size_t cols = 0;
      for (std::size_t r = 0; r < v.size(); ++r) {
        const std::string rw = where + "/" + std::to_string(r);
        if (!v[r].is_array() || v[r].empty()) {
          diags.error(rw, "parameter " + s.name + ": row " + std::to_string(r) +
                              " must be a non-empty array of numbers, got " + brief(v[r]));
          ok = false;
          continue;
        }
        if (r == 0) cols = v[r].size();
        if (v[r].size() != cols) {
          diags.error(rw, "parameter " + s.name + ": row " + std::to_string(r) + " has " + std::to_string(v[r].size()) +
                              " columns, row 0 has " + std::to_string(cols));
          ok = false;
          continue;
        }
        if (v.size() * cols > kMaxParamElements) {
          diags.error(where, "parameter " + s.name + " is larger than the limit of " +
                                 std::to_string(kMaxParamElements) + " elements");
          return false;
        }
        for (std::size_t c = 0; c < v[r].size(); ++c)
          ok = check_number(s, v[r][c], rw + "/" + std::to_string(c), false, diags) && ok;
      }
      return ok;
    }
    case ParamType::Json:
      return true;  // the block checks it
    case ParamType::Object:
      if (!v.is_object()) {
        diags.error(where, "parameter " + s.name + " must be an object, got " + brief(v));
        return false;
      }
      return true;
  }
  return false;
}

}  // namespace

std::optional<Params> Params::validate(const std::vector<ParamSpec>& specs, const json& given, const std::string& path,
                                       Diagnostics& diags) {
  const std::size_t before = diags.size();
  Params p;
  if (!given.is_null() && !given.is_object()) {
    diags.error(path, "\"params\" must be an object, got " + brief(given));
    return std::nullopt;
  }
  const json empty = json::object();
  const json& g = given.is_null() ? empty : given;
  for (auto it = g.begin(); it != g.end(); ++it) {
    bool known = false;
    for (const auto& s : specs) known = known || s.name == it.key();
    if (!known) {
      std::string names;
      for (const auto& s : specs) names += (names.empty() ? "" : ", ") + s.name;
      std::vector<std::string> known_names;
      for (const auto& s : specs) known_names.push_back(s.name);
      diags.error(JsonPath::raw(path) / it.key(), "unknown parameter \"" + it.key() + "\"" +
                                                      did_you_mean(it.key(), known_names) +
                                                      " (known: " + (names.empty() ? "none" : names) + ")");
    }
  }
  for (const auto& s : specs) {
    auto it = g.find(s.name);
    if (it == g.end()) {
      if (!s.computed_default.empty()) continue;  // the block computes it
      if (!s.default_value) {
        diags.error(path,
                    "missing required parameter \"" + s.name + "\" (" + s.describe_type() + ": " + s.description + ")");
        continue;
      }
      p.values_[s.name] = *s.default_value;
      continue;
    }
    if (check_value(s, *it, JsonPath::raw(path) / s.name, diags)) {
      p.values_[s.name] = *it;
      p.given_.push_back(s.name);
    }
  }
  if (diags.size() != before) return std::nullopt;
  return p;
}

std::string ParamSpec::describe_default() const {
  if (!computed_default.empty()) return computed_default;
  return default_value ? default_value->dump() : std::string();
}

Params Params::defaults(const std::vector<ParamSpec>& specs) { return from_json(specs, json::object()); }

Params Params::from_json(const std::vector<ParamSpec>& specs, const json& given) {
  Diagnostics d;
  auto p = validate(specs, given, "/params", d);
  if (!p) throw InputError("<params>", d);
  return *p;
}

const json& Params::at(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) throw std::logic_error("block reads parameter \"" + name + "\" that it did not declare");
  return *it;
}

double Params::number(const std::string& name) const { return at(name).get<double>(); }
long Params::integer(const std::string& name) const { return static_cast<long>(at(name).get<double>()); }
bool Params::boolean(const std::string& name) const { return at(name).get<bool>(); }
std::string Params::string(const std::string& name) const { return at(name).get<std::string>(); }
Eigen::VectorXd Params::vector(const std::string& name) const { return json_to_vector(at(name), name); }
Eigen::MatrixXd Params::matrix(const std::string& name) const { return json_to_matrix(at(name), name); }
const json& Params::object(const std::string& name) const { return at(name); }
std::vector<int> port_sizes(const Eigen::VectorXd& v) {
  if (v.size() > 256) reject(v, "lists more than 256 ports");
  std::vector<int> out;
  double total = 0;
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (v[i] < 1 || v[i] > static_cast<double>(kMaxParamElements) || std::floor(v[i]) != v[i])
      reject(v, "[" + std::to_string(i) + "] must be a whole number in [1, " + std::to_string(kMaxParamElements) +
                    "], got " + fmt_number(v[i]));
    total += v[i];
    out.push_back(static_cast<int>(v[i]));
  }
  if (total > static_cast<double>(kMaxParamElements))
    reject(v, "lists a total size over " + std::to_string(kMaxParamElements) + " elements");
  return out;
}

int elementwise_size(int size, std::initializer_list<const Eigen::VectorXd*> vectors) {
  for (const Eigen::VectorXd* v : vectors)
    if (v->size() > 1) return static_cast<int>(v->size());
  return size;
}

Eigen::VectorXd broadcast(const Eigen::VectorXd& v, int n, const std::string& why) {
  if (v.size() == 1) return Eigen::VectorXd::Constant(n, v[0]);
  if (v.size() != n)
    reject(v, "must have 1 or " + std::to_string(n) + " elements" + (why.empty() ? "" : " (" + why + ")") + ", got " +
                  std::to_string(v.size()));
  return v;
}

Eigen::MatrixXd square(const Eigen::MatrixXd& m, int n) {
  if (m.size() == 1) return m(0, 0) * Eigen::MatrixXd::Identity(n, n);
  if (m.rows() != n || m.cols() != n)
    reject(m, "must be " + std::to_string(n) + "x" + std::to_string(n) + " (or a number), got " +
                  std::to_string(m.rows()) + "x" + std::to_string(m.cols()));
  return m;
}

bool Params::was_given(const std::string& name) const {
  for (const auto& g : given_)
    if (g == name) return true;
  return false;
}

void Params::fail(const std::string& name, const std::string& message) { throw ParamError(name, message); }

Eigen::VectorXd json_to_vector(const json& j, const std::string& name) {
  if (j.is_number()) return Eigen::VectorXd::Constant(1, j.get<double>());
  if (!j.is_array()) Params::fail(name, "parameter " + name + " must be a vector, got " + brief(j));
  if (j.size() > kMaxParamElements) Params::fail(name, "parameter " + name + " is larger than the element limit");
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i) {
    if (!j[i].is_number()) Params::fail(name, "parameter " + name + "[" + std::to_string(i) + "] must be a number");
    v[static_cast<Eigen::Index>(i)] = j[i].get<double>();
    if (!std::isfinite(v[static_cast<Eigen::Index>(i)]))
      Params::fail(name, "parameter " + name + "[" + std::to_string(i) + "] must be finite");
  }
  return v;
}

Eigen::MatrixXd json_to_matrix(const json& j, const std::string& name) {
  if (j.is_number()) return Eigen::MatrixXd::Constant(1, 1, j.get<double>());
  if (!j.is_array() || j.empty() || !j[0].is_array())
    Params::fail(name, "parameter " + name + " must be a matrix (array of rows), got " + brief(j));
  const std::size_t rows = j.size(), cols = j[0].size();
  if (rows * cols > kMaxParamElements) Params::fail(name, "parameter " + name + " is larger than the element limit");
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  for (std::size_t r = 0; r < rows; ++r) {
    if (!j[r].is_array() || j[r].size() != cols)
      Params::fail(name, "parameter " + name + ": rows must all have " + std::to_string(cols) + " columns");
    Eigen::VectorXd row = json_to_vector(j[r], name);
    m.row(static_cast<Eigen::Index>(r)) = row.transpose();
  }
  return m;
}

}  // namespace blocksim
