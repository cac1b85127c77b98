#include "framework/expressions/equation_block.hpp"

#include <algorithm>

#include "framework/params.hpp"

namespace blocksim {

namespace {

using nlohmann::json;
using expr::Origin;

std::string pointer_token(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return "/" + out;
}

// A string or a list of strings, as a list; `what` names it in errors.
std::vector<std::string> strings_of(const json& v, const void* member, const std::string& path,
                                    const std::string& what, std::vector<Origin>& where) {
  std::vector<std::string> out;
  if (v.is_string()) {
    out.push_back(v.get<std::string>());
    where.push_back({member, path});
    return out;
  }
  if (!v.is_array())
    throw ParamError(member, path, ": " + what + " must be a string or a list of strings, got " + v.type_name());
  for (std::size_t i = 0; i < v.size(); ++i) {
    const std::string p = path + "/" + std::to_string(i);
    if (!v[i].is_string()) throw ParamError(member, p, ": must be a string (an expression), got " + std::string(v[i].type_name()));
    out.push_back(v[i].get<std::string>());
    where.push_back({member, p});
  }
  return out;
}

}  // namespace

EquationBlock::EquationBlock(const Settings& s, bool with_states) {
  const void* in_m = &s.inputs;
  if (!s.inputs.is_object()) throw ParamError(in_m, "", ": must be an object {\"name\": size}");
  t_slot_ = sys_.add_variable("t", {in_m, ""});
  // Inputs: ports in the order of their names (JSON objects are read sorted).
  for (const auto& [name, size] : s.inputs.items()) {
    const Origin at{in_m, pointer_token(name)};
    if (!size.is_number_integer() || size.get<long>() < 1 || size.get<long>() > 1'000'000)
      throw ParamError(in_m, at.subpath, ": the size of an input must be a whole number from 1 to 1000000, got " + size.dump());
    Vars v;
    v.size = static_cast<int>(size.get<long>());
    for (int k = 0; k < v.size; ++k) {
      const int slot = sys_.add_variable(name + "[" + std::to_string(k) + "]", at);
      if (k == 0) v.slot = slot;
    }
    if (v.size == 1) v.alias = sys_.add_variable(name, at);
    v.port = declare_input(name, v.size, "size " + std::to_string(v.size));
    inputs_.push_back(v);
  }
  // States.
  Eigen::VectorXd x0;
  std::vector<std::string> state_names;
  if (with_states) {
    const void* st_m = &s.states;
    if (!s.states.is_object() || s.states.empty())
      throw ParamError(st_m, "", ": must be an object of initial values, {\"y\": [1, 0, 0]}");
    std::vector<double> values;
    for (const auto& [name, init] : s.states.items()) {
      const Origin at{st_m, pointer_token(name)};
      std::vector<double> xs;
      if (init.is_number()) xs.push_back(init.get<double>());
      else if (init.is_array() && !init.empty() && std::all_of(init.begin(), init.end(), [](const json& e) { return e.is_number(); }))
        for (const auto& e : init) xs.push_back(e.get<double>());
      else
        throw ParamError(st_m, at.subpath, ": an initial value is a number or a non-empty list of numbers, got " + init.dump());
      for (double x : xs)
        if (!std::isfinite(x)) throw ParamError(st_m, at.subpath, ": initial values must be finite");
      if (values.size() + xs.size() > 1'000'000) throw ParamError(st_m, at.subpath, ": more than 1000000 states");
      Vars v;
      v.port = static_cast<int>(values.size());
      v.size = static_cast<int>(xs.size());
      for (int k = 0; k < v.size; ++k) {
        const int slot = sys_.add_variable(name + "[" + std::to_string(k) + "]", at);
        if (k == 0) v.slot = slot;
      }
      if (v.size == 1) v.alias = sys_.add_variable(name, at);
      states_.push_back(v);
      state_names.push_back(name);
      values.insert(values.end(), xs.begin(), xs.end());
    }
    x0 = Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
  }
  // Zero crossings and their modes (the names exist before any expression is parsed).
  const void* zc_m = &s.zero_crossings;
  std::vector<Origin> zc_where;
  std::vector<std::string> zc;
  if (!s.zero_crossings.is_null()) zc = strings_of(s.zero_crossings, zc_m, "", "zero_crossings", zc_where);
  num_zc_ = static_cast<int>(zc.size());
  for (int i = 0; i < num_zc_; ++i) {
    const int slot = sys_.add_variable("mode[" + std::to_string(i) + "]", zc_where[static_cast<std::size_t>(i)]);
    if (i == 0) mode_slot_ = slot;
  }
  // Constants.
  const void* c_m = &s.constants;
  if (!s.constants.is_object()) throw ParamError(c_m, "", ": must be an object {\"name\": number}");
  for (const auto& [name, value] : s.constants.items()) {
    if (!value.is_number())
      throw ParamError(c_m, pointer_token(name), ": a constant is a number, got " + value.dump());
    sys_.add_constant(name, value.get<double>(), {c_m, pointer_token(name)});
  }
  // Definitions, in order.
  {
    std::vector<Origin> where;
    const auto defs = s.definitions.is_null() ? std::vector<std::string>{}
                                              : strings_of(s.definitions, &s.definitions, "", "definitions", where);
    for (std::size_t i = 0; i < defs.size(); ++i) sys_.add_definition(defs[i], where[i]);
  }
  // Outputs.
  const void* out_m = &s.outputs;
  if (!s.outputs.is_null() && !(s.outputs.is_object() && !s.outputs.empty()))
    throw ParamError(out_m, "", ": must be an object {\"name\": expression or [expressions]}");
  if (s.outputs.is_null()) {
    if (!with_states) throw ParamError(out_m, "", ": an expression block needs at least one output");
    for (std::size_t i = 0; i < states_.size(); ++i) {
      declare_output(state_names[i], states_[i].size, Feedthrough::none(), "the state " + state_names[i]);
      outputs_.push_back({-1, states_[i].port, states_[i].size});
    }
  } else {
    for (const auto& [name, exprs] : s.outputs.items()) {
      std::vector<Origin> where;
      const auto list = strings_of(exprs, out_m, pointer_token(name), "an output", where);
      if (list.empty()) throw ParamError(out_m, pointer_token(name), ": an output needs at least one expression");
      const int group = sys_.add_group(list, where);
      std::vector<int> reads;
      for (const auto& in : inputs_) {
        const auto& r = sys_.slots_read(group);
        const bool hit = std::any_of(r.begin(), r.end(), [&](int sl) {
          return (sl >= in.slot && sl < in.slot + in.size) || sl == in.alias;
        });
        if (hit) reads.push_back(in.port);
      }
      declare_output(name, static_cast<int>(list.size()), Feedthrough::of(std::move(reads)),
                     "size " + std::to_string(list.size()));
      outputs_.push_back({group, 0, 0});
    }
  }
  // Derivatives, in state order.
  if (with_states) {
    const void* d_m = &s.derivatives;
    std::vector<std::string> all;
    std::vector<Origin> where;
    if (s.derivatives.is_object()) {
      for (const auto& [name, _] : s.derivatives.items())
        if (std::find(state_names.begin(), state_names.end(), name) == state_names.end())
          throw ParamError(d_m, pointer_token(name), ": \"" + name + "\" is not a state (states: " +
                                                         [&] { std::string o; for (auto& n : state_names) o += (o.empty() ? "" : ", ") + n; return o; }() + ")");
      for (std::size_t i = 0; i < state_names.size(); ++i) {
        const std::string key = pointer_token(state_names[i]);
        if (!s.derivatives.contains(state_names[i]))
          throw ParamError(d_m, "", ": the derivative of state \"" + state_names[i] + "\" is missing");
        const auto list = strings_of(s.derivatives.at(state_names[i]), d_m, key, "a derivative", where);
        if (static_cast<int>(list.size()) != states_[i].size)
          throw ParamError(d_m, key, ": " + std::to_string(list.size()) + " expressions for a state of size " +
                                         std::to_string(states_[i].size));
        all.insert(all.end(), list.begin(), list.end());
      }
    } else {
      if (states_.size() != 1)
        throw ParamError(d_m, "", ": with several states, derivatives is an object {\"state\": [expressions]}");
      all = strings_of(s.derivatives, d_m, "", "derivatives", where);
      if (static_cast<int>(all.size()) != states_[0].size)
        throw ParamError(d_m, "", ": " + std::to_string(all.size()) + " expressions for " +
                                      std::to_string(states_[0].size) + " states");
    }
    derivatives_ = sys_.add_group(all, where);
    declare_state(x0);
  }
  if (num_zc_ > 0) {
    zero_crossings_ = sys_.add_group(zc, zc_where);
    declare_modes(Eigen::VectorXi::Ones(num_zc_));
    declare_zero_crossings(zc);
  }
  ws_ = declare_scratch([this] { return sys_.make_workspace(); });
}

expr::ExpressionWorkspace& EquationBlock::load(const Context& ctx, const int* modes) const {
  expr::ExpressionWorkspace& ws = *ctx.scratch(ws_);
  double* v = ws.slots();
  v[t_slot_] = ctx.time();
  for (const auto& in : inputs_) {
    const auto u = ctx.input(in.port);
    std::copy(u.data(), u.data() + in.size, v + in.slot);
    if (in.alias >= 0) v[in.alias] = u[0];
  }
  if (!states_.empty()) {
    const auto x = ctx.state();
    for (const auto& st : states_) {
      std::copy(x.data() + st.port, x.data() + st.port + st.size, v + st.slot);
      if (st.alias >= 0) v[st.alias] = x[st.port];
    }
  }
  for (int i = 0; i < num_zc_; ++i) v[mode_slot_ + i] = modes ? modes[i] : ctx.mode(i);
  return ws;
}

void EquationBlock::calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const Output& o = outputs_[static_cast<std::size_t>(port)];
  if (o.group < 0) {
    y = ctx.state().segment(o.state, o.size);
    return;
  }
  const double* r = load(ctx, nullptr).eval(o.group);
  std::copy(r, r + y.size(), y.data());
}

void EquationBlock::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  if (derivatives_ < 0) return;
  const double* r = load(ctx, nullptr).eval(derivatives_);
  std::copy(r, r + xdot.size(), xdot.data());
}

void EquationBlock::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  if (zero_crossings_ < 0) return;
  const double* r = load(ctx, nullptr).eval(zero_crossings_);
  std::copy(r, r + g.size(), g.data());
}

bool EquationBlock::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                                 Eigen::Ref<Eigen::VectorXd>) const {
  if (zero_crossings_ < 0) return false;
  // g with the modes as they are now (the block's zero crossings may read them).
  const double* g = load(ctx, modes.data()).eval(zero_crossings_);
  bool changed = false;
  for (int i = 0; i < num_zc_; ++i) {
    int m = modes[i];
    if (crossed[i] > 0) m = 1;
    else if (crossed[i] < 0) m = -1;
    else if (g[i] > 0) m = 1;
    else if (g[i] < 0) m = -1;
    changed = changed || m != modes[i];
    modes[i] = m;
  }
  return changed;
}

}  // namespace blocksim
