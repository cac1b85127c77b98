// Block parameters: typed declarations (ParamSpec) and validated values (Params).
//
// A block type lists its parameters as ParamSpecs: name, type, default (or required),
// allowed range, description. The loader checks a diagram's "params" object against that
// list -- unknown keys, missing required keys, wrong types, non-finite numbers and values
// out of range are all reported with their JSON path -- and fills in defaults. Blocks then
// read typed values from Params; they never see raw, unchecked JSON.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <initializer_list>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "framework/core/diagnostics.hpp"

namespace blocksim {

enum class ParamType {
  Number,   // a finite double
  Integer,  // a whole number
  Bool,
  String,  // optionally restricted to `choices`
  Vector,  // a number (length 1) or an array of numbers
  Matrix,  // a number (1x1) or an array of equal-length rows
  Object,  // a JSON object checked by the block itself (e.g. a robot model)
  Json,    // any JSON value checked by the block itself (`json_schema` describes it)
};
const char* to_string(ParamType t);

// Largest vector or matrix a parameter may hold (elements): refuses absurd sizes up front.
inline constexpr std::size_t kMaxParamElements = 1'000'000;

struct ParamSpec {
  std::string name;
  ParamType type = ParamType::Number;
  std::string description;
  std::optional<nlohmann::json> default_value;  // nullopt: the parameter is required
  std::optional<double> min, max;               // bounds on every element (numbers)
  bool min_exclusive = false, max_exclusive = false;
  std::vector<std::string> choices;  // allowed strings
  // A default computed by the block from other parameters ("tau_r"): the parameter is
  // optional, has no fixed default, and this text says what it defaults to.
  std::string computed_default;
  // For Json parameters: the JSON Schema of the value (`blocksim schema`); null: any.
  nlohmann::json json_schema;
  // A typical value of a parameter without a fixed default: `blocksim blocks` builds the
  // block from the defaults and these to show its ports, and prints them as the example.
  std::optional<nlohmann::json> example_value;

  // Fluent constructors for the common cases.
  static ParamSpec number(std::string name, std::optional<double> def, std::string doc);
  static ParamSpec integer(std::string name, std::optional<long> def, std::string doc);
  static ParamSpec boolean(std::string name, bool def, std::string doc);
  static ParamSpec string(std::string name, std::optional<std::string> def, std::vector<std::string> choices,
                          std::string doc);
  static ParamSpec vector(std::string name, std::optional<nlohmann::json> def, std::string doc);
  static ParamSpec matrix(std::string name, std::optional<nlohmann::json> def, std::string doc);
  static ParamSpec object(std::string name, nlohmann::json def, std::string doc);
  // Any JSON value (nullopt default: required), described to users by `schema`.
  static ParamSpec any(std::string name, std::optional<nlohmann::json> def, nlohmann::json schema, std::string doc);
  ParamSpec& positive() {
    min = 0.0;
    min_exclusive = true;
    return *this;
  }
  ParamSpec& nonnegative() {
    min = 0.0;
    min_exclusive = false;
    return *this;
  }
  ParamSpec& at_least(double v) {
    min = v;
    min_exclusive = false;
    return *this;
  }
  ParamSpec& at_most(double v) {
    max = v;
    max_exclusive = false;
    return *this;
  }
  // Optional, defaulting to what the block computes (`rule` documents it); the block reads
  // it only when was_given().
  ParamSpec& defaults_to(std::string rule) {
    default_value.reset();
    computed_default = std::move(rule);
    return *this;
  }
  ParamSpec& example(nlohmann::json v) {
    example_value = std::move(v);
    return *this;
  }
  bool required() const { return !default_value && computed_default.empty(); }
  // "1e-3", "tau_r" (a computed default) or "" (required): for `blocksim blocks`.
  std::string describe_default() const;

  // "number > 0", "vector, elements in [0, 1]" ...: for `blocksim blocks`.
  std::string describe_type() const;
};

// A block's own consistency check failed (shapes that do not agree, a matrix that must be
// positive definite ...). The loader turns it into a diagnostic at /blocks/i/params/<param>.
// Blocks throw it with reject(member, ...), naming the parameter by the settings member it
// filled; ParamList turns that into the parameter's name.
class ParamError : public std::runtime_error {
 public:
  ParamError(std::string param, const std::string& message) : std::runtime_error(message), param_(std::move(param)) {}
  // For the parameter held in the settings member at `member` (at `subpath` inside it, a
  // JSON pointer such as "/m1" for an object parameter); `message` follows its name.
  ParamError(const void* member, std::string subpath, const std::string& message)
      : std::runtime_error(message), member_(member), subpath_(std::move(subpath)) {}
  const std::string& param() const { return param_; }
  const void* member() const { return member_; }
  const std::string& subpath() const { return subpath_; }

 private:
  std::string param_;
  const void* member_ = nullptr;
  std::string subpath_;
};

// Rejects the value of the parameter held in `member` (a member of the block's settings, or
// an element of one): "<name> <message>", reported at the parameter's JSON path.
template <class T>
[[noreturn]] void reject(const T& member, const std::string& message) {
  throw ParamError(static_cast<const void*>(&member), {}, message);
}
// The same for a value inside an object parameter, at JSON pointer `subpath` ("/m1").
template <class T>
[[noreturn]] void reject_at(const T& member, const std::string& subpath, const std::string& message) {
  throw ParamError(static_cast<const void*>(&member), subpath, message);
}

// Checks on a parameter's value (a member of the block's settings); each rejects `v`.
// A vector of n elements; a number broadcasts to all n. `why` says where n comes from
// ("one per joint of the model").
Eigen::VectorXd broadcast(const Eigen::VectorXd& v, int n, const std::string& why = {});
// The signal size of an element-wise block: the length of the first of `vectors` with more
// than one element, else `size` (broadcast() then checks the others against it).
int elementwise_size(int size, std::initializer_list<const Eigen::VectorXd*> vectors);
// A square matrix of size n; a number means that multiple of the identity.
Eigen::MatrixXd square(const Eigen::MatrixXd& m, int n);
// Port sizes: whole numbers >= 1, at most 256 of them, at most kMaxParamElements in total.
std::vector<int> port_sizes(const Eigen::VectorXd& v);

// Checked parameter values of one block instance, defaults filled in.
class Params {
 public:
  Params() = default;
  // Checks `given` against `specs`, reporting problems under `path` ("/blocks/3/params").
  // Returns nullopt when anything is wrong.
  static std::optional<Params> validate(const std::vector<ParamSpec>& specs, const nlohmann::json& given,
                                        const std::string& path, Diagnostics& diags);
  // All defaults (used by `blocksim blocks` and by tests).
  static Params defaults(const std::vector<ParamSpec>& specs);
  static Params from_json(const std::vector<ParamSpec>& specs, const nlohmann::json& given);

  double number(const std::string& name) const;
  long integer(const std::string& name) const;
  bool boolean(const std::string& name) const;
  std::string string(const std::string& name) const;
  Eigen::VectorXd vector(const std::string& name) const;
  Eigen::MatrixXd matrix(const std::string& name) const;
  const nlohmann::json& object(const std::string& name) const;
  bool was_given(const std::string& name) const;  // set in the diagram, not defaulted
  const nlohmann::json& values() const { return values_; }

  // Throws a ParamError for `name`, for the block's own cross-checks.
  [[noreturn]] static void fail(const std::string& name, const std::string& message);

 private:
  const nlohmann::json& at(const std::string& name) const;
  nlohmann::json values_ = nlohmann::json::object();
  std::vector<std::string> given_;
};

// Reads a JSON number array or a number into a vector / a matrix; used by Params and
// by blocks that read nested objects (robot models). Throws ParamError(name) on bad shapes.
Eigen::VectorXd json_to_vector(const nlohmann::json& j, const std::string& name);
Eigen::MatrixXd json_to_matrix(const nlohmann::json& j, const std::string& name);
// A short rendering of a JSON value for messages (truncated).
std::string brief(const nlohmann::json& j);
// JSON number formatting shared by messages.
std::string fmt_number(double v);

}  // namespace blocksim
