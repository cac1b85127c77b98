// ParamList<S>: a block type's parameters, each declared once and bound to the member of
// the block's settings struct S that it fills.
//
//   struct Settings { Eigen::VectorXd lower, upper; bool zero_crossings; };
//   ParamList<Settings> p;
//   p.add(&Settings::lower, ParamSpec::vector("lower", -1.0, "lower limit"));
//   p.add(&Settings::zero_crossings, ParamSpec::boolean("zero_crossings", true, "events"));
//   return make_block_type<Saturation>("saturation", "...", std::move(p));
//
// The declaration is the only place a parameter's name, default, range and documentation
// are written: the loader validates the diagram's values against it, `blocksim blocks` and
// `blocksim schema` print it, and the block's constructor receives a filled `const S&` (it
// never looks a parameter up by name). A block's own cross-check names the parameter by its
// member: `reject(s.upper, "must not be below lower")` is reported at
// /blocks/i/params/upper as "upper must not be below lower" (a message starting with "["
// follows the name directly: "sizes[2] must be ...").
//
// Member types and the parameter types they take:
//   double <- number       long, int <- integer     bool <- bool      std::string <- string
//   Eigen::VectorXd <- vector     Eigen::MatrixXd <- matrix     nlohmann::json <- object
//   std::optional<T>: set only when the diagram gives it (for computed defaults, `defaults_to`)
//   Given<T>: the value (default filled in) and whether the diagram gave it
// Parameters shared by several blocks are a ParamList<G> of their own, added with
// add_group(&S::g, list) for a member `G g`.
#pragma once

#include <functional>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "framework/core/params.hpp"

namespace blocksim {

// A parameter's value and whether the diagram set it (false: the default).
template <class T>
struct Given {
  T value{};
  bool given = false;
  operator const T&() const { return value; }
};

namespace detail {

template <class T>
struct param_member;  // which ParamType a member of type T takes, and how it is read

template <>
struct param_member<double> {
  static constexpr ParamType types[] = {ParamType::Number};
  static double read(const Params& p, const std::string& n) { return p.number(n); }
};
template <>
struct param_member<long> {
  static constexpr ParamType types[] = {ParamType::Integer};
  static long read(const Params& p, const std::string& n) { return p.integer(n); }
};
template <>
struct param_member<int> {
  static constexpr ParamType types[] = {ParamType::Integer};
  static int read(const Params& p, const std::string& n) { return static_cast<int>(p.integer(n)); }
};
template <>
struct param_member<bool> {
  static constexpr ParamType types[] = {ParamType::Bool};
  static bool read(const Params& p, const std::string& n) { return p.boolean(n); }
};
template <>
struct param_member<std::string> {
  static constexpr ParamType types[] = {ParamType::String};
  static std::string read(const Params& p, const std::string& n) { return p.string(n); }
};
template <>
struct param_member<Eigen::VectorXd> {
  static constexpr ParamType types[] = {ParamType::Vector};
  static Eigen::VectorXd read(const Params& p, const std::string& n) { return p.vector(n); }
};
template <>
struct param_member<Eigen::MatrixXd> {
  static constexpr ParamType types[] = {ParamType::Matrix};
  static Eigen::MatrixXd read(const Params& p, const std::string& n) { return p.matrix(n); }
};
template <>
struct param_member<nlohmann::json> {
  static constexpr ParamType types[] = {ParamType::Object, ParamType::Json};
  static const nlohmann::json& read(const Params& p, const std::string& n) { return p.object(n); }
};
template <class T>
struct param_member<std::optional<T>> {
  static constexpr auto& types = param_member<T>::types;
  static std::optional<T> read(const Params& p, const std::string& n) {
    if (!p.was_given(n)) return std::nullopt;
    return T(param_member<T>::read(p, n));
  }
};
template <class T>
struct param_member<Given<T>> {
  static constexpr auto& types = param_member<T>::types;
  static Given<T> read(const Params& p, const std::string& n) {
    return Given<T>{T(param_member<T>::read(p, n)), p.was_given(n)};
  }
};

}  // namespace detail

template <class S>
class ParamList {
 public:
  // Declares `spec` as the parameter that fills `member`. The spec's type must be one the
  // member's type takes (see above); a mismatch is a programming error, thrown here.
  template <class T>
  ParamSpec& add(T S::*member, ParamSpec spec) {
    bool ok = false;
    for (ParamType t : detail::param_member<T>::types) ok = ok || t == spec.type;
    if (!ok)
      throw std::invalid_argument("parameter \"" + spec.name + "\": a " + to_string(spec.type) +
                                  " parameter cannot fill this member's type");
    for (const auto& s : specs_)
      if (s.name == spec.name) throw std::invalid_argument("parameter \"" + spec.name + "\" is declared twice");
    const bool computed = !spec.required() && !spec.default_value;
    if (computed != is_optional<T>::value)
      throw std::invalid_argument("parameter \"" + spec.name + "\": " +
                                  (computed ? "a computed default needs a std::optional member"
                                            : "a std::optional member is for a computed default (defaults_to); "
                                              "use Given<T> to know whether a defaulted value was given"));
    Binding b;
    b.fill = [member, name = spec.name](const Params& p, S& s) { s.*member = detail::param_member<T>::read(p, name); };
    b.holds = [member](const S& s, const void* addr) { return within(s.*member, addr); };
    b.name = spec.name;
    bindings_.push_back(std::move(b));
    specs_.push_back(std::move(spec));
    return specs_.back();
  }

  // A member S inherits from a base struct B (a block's settings extending another's).
  template <class T, class B>
  requires(std::is_base_of_v<B, S> && !std::is_same_v<B, S>) ParamSpec& add(T B::*member, ParamSpec spec) {
    return add(static_cast<T S::*>(member), std::move(spec));
  }

  // Adds every parameter of `group` (a ParamList of the member's own struct G).
  template <class G>
  void add_group(G S::*member, const ParamList<G>& group) {
    for (const auto& spec : group.specs())
      for (const auto& s : specs_)
        if (s.name == spec.name) throw std::invalid_argument("parameter \"" + spec.name + "\" is declared twice");
    for (const auto& gb : group.bindings_) {
      Binding b;
      b.fill = [member, f = gb.fill](const Params& p, S& s) { f(p, s.*member); };
      b.holds = [member, h = gb.holds](const S& s, const void* addr) { return h(s.*member, addr); };
      b.name = gb.name;
      bindings_.push_back(std::move(b));
    }
    specs_.insert(specs_.end(), group.specs().begin(), group.specs().end());
  }

  const std::vector<ParamSpec>& specs() const { return specs_; }

  // The settings for checked values `p` (from Params::validate or Params::from_json).
  S fill(const Params& p) const {
    S s{};
    for (const auto& b : bindings_) b.fill(p, s);
    return s;
  }
  // Fills `s` in place (S need not be copyable).
  void fill(const Params& p, S& s) const {
    for (const auto& b : bindings_) b.fill(p, s);
  }

  // The name of the parameter whose member (or an element of it) is at `addr` in `s`;
  // empty when none is.
  std::string name_of(const S& s, const void* addr) const {
    for (const auto& b : bindings_)
      if (b.holds(s, addr)) return b.name;
    return {};
  }

  // Runs `f` (which constructs from `s`), turning a reject(member, ...) into a ParamError
  // that names the member's parameter.
  template <class F>
  auto naming_errors(const S& s, F&& f) const -> decltype(f()) {
    try {
      return f();
    } catch (const ParamError& e) {
      if (e.member() == nullptr) throw;
      const std::string name = name_of(s, e.member());
      const std::string what = e.what();
      if (name.empty()) throw ParamError(e.subpath().empty() ? "" : e.subpath().substr(1), what);
      const std::string where = name + e.subpath();
      const bool joined = what.starts_with("[") || what.starts_with(":");
      throw ParamError(where, where + (joined ? "" : " ") + what);
    }
  }

 private:
  template <class>
  friend class ParamList;
  template <class T>
  struct is_optional : std::false_type {};
  template <class T>
  struct is_optional<std::optional<T>> : std::true_type {};

  // Does `addr` point into member `m` (its start, or a part of it such as Given<T>::given)?
  template <class T>
  static bool within(const T& m, const void* addr) {
    const char* a = static_cast<const char*>(addr);
    const char* b = reinterpret_cast<const char*>(&m);
    return a >= b && a < b + sizeof(T);
  }

  struct Binding {
    std::function<void(const Params&, S&)> fill;
    std::function<bool(const S&, const void*)> holds;
    std::string name;
  };
  std::vector<ParamSpec> specs_;
  std::vector<Binding> bindings_;
};

}  // namespace blocksim
