#include "blocks/equations/equation_block.hpp"

#include <algorithm>

#include "framework/core/params.hpp"

namespace blocksim {

namespace {

using expr::Origin;
using nlohmann::json;

std::string pointer_token(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~')
      out += "~0";
    else if (c == '/')
      out += "~1";
    else
      out += c;
  }
  return "/" + out;
}

// A string or a list of strings, as a list; `what` names it in errors.
std::vector<std::string> strings_of(const json& v, const void* member, const std::string& path, const std::string& what,
                                    std::vector<Origin>& where) {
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
    if (!v[i].is_string())
      throw ParamError(member, p, ": must be a string (an expression), got " + std::string(v[i].type_name()));
    out.push_back(v[i].get<std::string>());
    where.push_back({member, p});
  }
  return out;
}

}  // namespace

EquationBlock::EquationBlock(const Settings& s, bool with_states) {
  if (!s.inputs.is_object()) throw ParamError(&s.inputs, "", ": must be an object {\"name\": size}");
  t_slot_ = sys_.add_variable("t", {&s.inputs, ""});
  read_inputs(s);
  std::vector<std::string> state_names;
  const Eigen::VectorXd x0 = with_states ? read_states(s, state_names) : Eigen::VectorXd();
  // Zero crossings and their modes (the names exist before any expression is parsed).
  std::vector<Origin> zc_where;
  const std::vector<std::string> zc = read_zero_crossing_names(s, zc_where);
  read_constants_and_definitions(s);
  read_outputs(s, with_states, state_names);
  if (with_states) {
    read_derivatives(s, state_names);
    declare_state(x0);
  }
  if (!s.jacobian.is_null()) {
    std::vector<std::string> output_names;
    for (int p = 0; p < num_outputs(); ++p) output_names.push_back(output_port(p).name);
    read_jacobian(s, state_names, output_names);
  }
  if (num_zc_ > 0) {
    zero_crossings_ = sys_.add_group(zc, zc_where);
    declare_modes(Eigen::VectorXi::Ones(num_zc_));
    declare_zero_crossings(zc);
  }
  ws_ = declare_scratch([this] { return sys_.make_workspace(); });
}

// Inputs: ports in the order of their names (JSON objects are read sorted).
void EquationBlock::read_inputs(const Settings& s) {
  const void* in_m = &s.inputs;
  for (const auto& [name, size] : s.inputs.items()) {
    const Origin at{in_m, pointer_token(name)};
    if (!size.is_number_integer() || size.get<long>() < 1 || size.get<long>() > 1'000'000)
      throw ParamError(in_m, at.subpath,
                       ": the size of an input must be a whole number from 1 to 1000000, got " + size.dump());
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
}

Eigen::VectorXd EquationBlock::read_states(const Settings& s, std::vector<std::string>& state_names) {
  const void* st_m = &s.states;
  if (!s.states.is_object() || s.states.empty())
    throw ParamError(st_m, "", ": must be an object of initial values, {\"y\": [1, 0, 0]}");
  std::vector<double> values;
  for (const auto& [name, init] : s.states.items()) {
    const Origin at{st_m, pointer_token(name)};
    std::vector<double> xs;
    if (init.is_number())
      xs.push_back(init.get<double>());
    else if (init.is_array() && !init.empty() &&
             std::all_of(init.begin(), init.end(), [](const json& e) { return e.is_number(); }))
      for (const auto& e : init) xs.push_back(e.get<double>());
    else
      throw ParamError(st_m, at.subpath,
                       ": an initial value is a number or a non-empty list of numbers, got " + init.dump());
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
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

std::vector<std::string> EquationBlock::read_zero_crossing_names(const Settings& s, std::vector<Origin>& zc_where) {
  const void* zc_m = &s.zero_crossings;
  std::vector<std::string> zc;
  if (!s.zero_crossings.is_null()) zc = strings_of(s.zero_crossings, zc_m, "", "zero_crossings", zc_where);
  num_zc_ = static_cast<int>(zc.size());
  for (int i = 0; i < num_zc_; ++i) {
    const int slot = sys_.add_variable("mode[" + std::to_string(i) + "]", zc_where[static_cast<std::size_t>(i)]);
    if (i == 0) mode_slot_ = slot;
  }
  return zc;
}

void EquationBlock::read_constants_and_definitions(const Settings& s) {
  const void* c_m = &s.constants;
  if (!s.constants.is_object()) throw ParamError(c_m, "", ": must be an object {\"name\": number}");
  for (const auto& [name, value] : s.constants.items()) {
    if (!value.is_number()) throw ParamError(c_m, pointer_token(name), ": a constant is a number, got " + value.dump());
    sys_.add_constant(name, value.get<double>(), {c_m, pointer_token(name)});
  }
  // Definitions, in order.
  {
    std::vector<Origin> where;
    const auto defs = s.definitions.is_null() ? std::vector<std::string>{}
                                              : strings_of(s.definitions, &s.definitions, "", "definitions", where);
    for (std::size_t i = 0; i < defs.size(); ++i) sys_.add_definition(defs[i], where[i]);
  }
}

void EquationBlock::read_outputs(const Settings& s, bool with_states, const std::vector<std::string>& state_names) {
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
        const bool hit = std::any_of(
            r.begin(), r.end(), [&](int sl) { return (sl >= in.slot && sl < in.slot + in.size) || sl == in.alias; });
        if (hit) reads.push_back(in.port);
      }
      declare_output(name, static_cast<int>(list.size()), Feedthrough::of(std::move(reads)),
                     "size " + std::to_string(list.size()));
      outputs_.push_back({group, 0, 0});
    }
  }
}

// Derivatives, in state order.
void EquationBlock::read_derivatives(const Settings& s, const std::vector<std::string>& state_names) {
  const void* d_m = &s.derivatives;
  std::vector<std::string> all;
  std::vector<Origin> where;
  if (s.derivatives.is_object()) {
    for (const auto& [name, _] : s.derivatives.items())
      if (std::find(state_names.begin(), state_names.end(), name) == state_names.end())
        throw ParamError(
            d_m, pointer_token(name), ": \"" + name + "\" is not a state (states: " + [&] {
              std::string o;
              for (auto& n : state_names) o += (o.empty() ? "" : ", ") + n;
              return o;
            }() + ")");
    for (std::size_t i = 0; i < state_names.size(); ++i) {
      const std::string key = pointer_token(state_names[i]);
      if (!s.derivatives.contains(state_names[i]))
        throw ParamError(d_m, "", ": the derivative of state \"" + state_names[i] + "\" is missing");
      const auto list = strings_of(s.derivatives.at(state_names[i]), d_m, key, "a derivative", where);
      if (static_cast<int>(list.size()) != states_[i].size)
        throw ParamError(
            d_m, key,
            ": " + std::to_string(list.size()) + " expressions for a state of size " + std::to_string(states_[i].size));
      all.insert(all.end(), list.begin(), list.end());
    }
  } else {
    if (states_.size() != 1)
      throw ParamError(d_m, "", ": with several states, derivatives is an object {\"state\": [expressions]}");
    all = strings_of(s.derivatives, d_m, "", "derivatives", where);
    if (static_cast<int>(all.size()) != states_[0].size)
      throw ParamError(
          d_m, "",
          ": " + std::to_string(all.size()) + " expressions for " + std::to_string(states_[0].size) + " states");
  }
  derivatives_ = sys_.add_group(all, where);
}

// "jacobian": {"y'/y": [[...], ...], "out/u": [[...]]}: each key a row group (a state's
// derivative, written with a prime, or an output) and a column variable (a state or an
// input); each value a matrix of expressions, "0" a structural zero.
void EquationBlock::read_jacobian(const Settings& s, const std::vector<std::string>& state_names,
                                  const std::vector<std::string>& output_names) {
  const void* m = &s.jacobian;
  if (!s.jacobian.is_object()) throw ParamError(m, "", ": must be an object {\"y'/y\": [[expressions], ...]}");
  has_jac_ = true;
  JacEntries parts;                                        // per part (by kind, output, input): its entries
  std::vector<std::pair<std::string, std::string>> given;  // (row group, column variable)
  for (const auto& [key, matrix] : s.jacobian.items())
    given.push_back(read_jacobian_key(key, matrix, m, state_names, output_names, parts));
  require_jacobian_pairs(m, state_names, output_names, given);
  declare_jacobian_parts(parts);
}

std::pair<std::string, std::string> EquationBlock::read_jacobian_key(const std::string& key, const json& matrix,
                                                                     const void* m,
                                                                     const std::vector<std::string>& state_names,
                                                                     const std::vector<std::string>& output_names,
                                                                     JacEntries& parts) {
  auto state_index = [&](const std::string& n) {
    const auto it = std::find(state_names.begin(), state_names.end(), n);
    return it == state_names.end() ? -1 : static_cast<int>(it - state_names.begin());
  };
  auto part_entries = [&](const JacobianPart& p) -> std::vector<JacEntry>& {
    for (auto& [q, v] : parts)
      if (q == p) return v;
    parts.emplace_back(p, std::vector<JacEntry>{});
    return parts.back().second;
  };
  const std::string at = pointer_token(key);
  const auto slash = key.find('/');
  if (slash == std::string::npos)
    throw ParamError(
        m, at, ": a key is \"row/column\": \"y'/y\" (state y's derivatives by y), \"out/u\" (output out by input u)");
  std::string row = key.substr(0, slash), col = key.substr(slash + 1);
  const bool derivative = !row.empty() && row.back() == '\'';
  if (derivative) row.pop_back();
  int row_offset = 0, rows = 0, out_port = -1;
  if (derivative) {
    const int i = state_index(row);
    if (i < 0)
      throw ParamError(m, at,
                       ": \"" + row + "\" is not a state" + (state_names.empty() ? " (the block has none)" : ""));
    row_offset = states_[static_cast<std::size_t>(i)].port;
    rows = states_[static_cast<std::size_t>(i)].size;
  } else {
    const auto it = std::find(output_names.begin(), output_names.end(), row);
    if (it == output_names.end())
      throw ParamError(m, at,
                       ": \"" + row + "\" is not an output (a state's derivatives are written \"" + row + "'\")");
    out_port = static_cast<int>(it - output_names.begin());
    if (outputs_[static_cast<std::size_t>(out_port)].group < 0)
      throw ParamError(m, at, ": output \"" + row + "\" is the state itself: its derivatives are known");
    rows = output_port(out_port).size;
  }
  const int si = state_index(col), ui = find_input(col);
  if (si < 0 && ui < 0) throw ParamError(m, at, ": \"" + col + "\" is neither a state nor an input");
  int col_offset = 0, cols = 0;
  JacobianPart part;
  if (si >= 0) {
    col_offset = states_[static_cast<std::size_t>(si)].port;
    cols = states_[static_cast<std::size_t>(si)].size;
    part = derivative ? JacobianPart::dxdot_dx() : JacobianPart::dy_dx(out_port);
  } else {
    const auto& ft = output_port(std::max(out_port, 0)).feedthrough;
    if (!derivative && std::find(ft.begin(), ft.end(), ui) == ft.end())
      throw ParamError(m, at,
                       ": output \"" + row + "\" does not read input \"" + col + "\": its derivative by it is 0");
    cols = input_port(ui).size;
    part = derivative ? JacobianPart::dxdot_du(ui) : JacobianPart::dy_du(out_port, ui);
  }
  if (!matrix.is_array() || static_cast<int>(matrix.size()) != rows)
    throw ParamError(m, at,
                     ": must be " + std::to_string(rows) + " rows (lists of " + std::to_string(cols) + " expressions)");
  auto& entries = part_entries(part);
  for (int r = 0; r < rows; ++r) {
    const json& line = matrix[static_cast<std::size_t>(r)];
    const std::string rp = at + "/" + std::to_string(r);
    if (!line.is_array() || static_cast<int>(line.size()) != cols)
      throw ParamError(m, rp, ": a row is a list of " + std::to_string(cols) + " expressions");
    for (int c = 0; c < cols; ++c) {
      const json& e = line[static_cast<std::size_t>(c)];
      const std::string ep = rp + "/" + std::to_string(c);
      if (!e.is_string())
        throw ParamError(m, ep, ": must be a string (an expression), got " + std::string(e.type_name()));
      std::string text = e.get<std::string>();
      const auto first = text.find_first_not_of(" \t"), last = text.find_last_not_of(" \t");
      if (first == std::string::npos) throw ParamError(m, ep, ": an empty expression");
      if (text.substr(first, last - first + 1) == "0") continue;  // a structural zero
      entries.push_back({row_offset + r, col_offset + c, std::move(text), {m, ep}});
    }
  }
  return {derivative ? row + "'" : row, col};
}

// Every pair the maths read must be there: a missing one would be a silent zero.
void EquationBlock::require_jacobian_pairs(const void* m, const std::vector<std::string>& state_names,
                                           const std::vector<std::string>& output_names,
                                           const std::vector<std::pair<std::string, std::string>>& given) const {
  auto reads = [&](int group, int slot, int size, int alias) {
    const auto& r = sys_.slots_read(group);
    return std::any_of(r.begin(), r.end(), [&](int sl) { return (sl >= slot && sl < slot + size) || sl == alias; });
  };
  auto require = [&](const std::string& row, int group) {
    for (std::size_t i = 0; i < states_.size(); ++i)
      if (reads(group, states_[i].slot, states_[i].size, states_[i].alias) &&
          std::find(given.begin(), given.end(), std::make_pair(row, state_names[i])) == given.end())
        throw ParamError(m, "",
                         ": \"" + row + "/" + state_names[i] + "\" is missing (the expressions of " + row + " read " +
                             state_names[i] + ")");
    for (const auto& in : inputs_)
      if (reads(group, in.slot, in.size, in.alias) &&
          std::find(given.begin(), given.end(), std::make_pair(row, input_port(in.port).name)) == given.end())
        throw ParamError(m, "",
                         ": \"" + row + "/" + input_port(in.port).name + "\" is missing (the expressions of " + row +
                             " read " + input_port(in.port).name + ")");
  };
  if (derivatives_ >= 0) {
    // The derivatives group holds every state's; check per state vector by its rows' reads
    // (one group: a pair counts for every state vector when any of them reads it).
    for (std::size_t i = 0; i < states_.size(); ++i) require(state_names[i] + "'", derivatives_);
  }
  for (int p = 0; p < num_outputs(); ++p)
    if (outputs_[static_cast<std::size_t>(p)].group >= 0)
      require(output_names[static_cast<std::size_t>(p)], outputs_[static_cast<std::size_t>(p)].group);
}

// Parts: their patterns and one group of expressions each; state outputs: identity.
void EquationBlock::declare_jacobian_parts(JacEntries& parts) {
  for (auto& [part, entries] : parts) {
    SparsityPattern pattern;
    std::vector<std::string> exprs;
    std::vector<Origin> where;
    for (auto& e : entries) {
      pattern.emplace_back(e.r, e.c);
      exprs.push_back(e.e);
      where.push_back(e.at);
    }
    declare_sparsity(part, std::move(pattern));
    jac_parts_.push_back({part, exprs.empty() ? -2 : sys_.add_group(exprs, where)});
  }
  // Parts nobody gave: structurally zero.
  auto declared = [&](const JacobianPart& p) {
    return std::any_of(parts.begin(), parts.end(), [&](const auto& q) { return q.first == p; });
  };
  if (num_states() > 0 || !states_.empty()) {
    if (!declared(JacobianPart::dxdot_dx())) declare_sparsity(JacobianPart::dxdot_dx(), {});
    for (int i = 0; i < num_inputs(); ++i)
      if (!declared(JacobianPart::dxdot_du(i))) declare_sparsity(JacobianPart::dxdot_du(i), {});
  }
  for (int p = 0; p < num_outputs(); ++p) {
    const Output& o = outputs_[static_cast<std::size_t>(p)];
    if (o.group < 0) {
      SparsityPattern id;
      for (int k = 0; k < o.size; ++k) id.emplace_back(k, o.state + k);
      declare_sparsity(JacobianPart::dy_dx(p), std::move(id));
      jac_parts_.push_back({JacobianPart::dy_dx(p), -1});
      continue;
    }
    if (!declared(JacobianPart::dy_dx(p))) declare_sparsity(JacobianPart::dy_dx(p), {});
    for (int i : output_port(p).feedthrough)
      if (!declared(JacobianPart::dy_du(p, i))) declare_sparsity(JacobianPart::dy_du(p, i), {});
  }
}

void EquationBlock::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  bool loaded = false;
  for (const JacPart& jp : jac_parts_) {
    auto v = J.values(jp.part);
    if (jp.group == -1) {
      v.setOnes();
      continue;
    }
    if (jp.group < 0) continue;
    if (!loaded) load(ctx, nullptr), loaded = true;
    const double* r = ctx.scratch(ws_)->eval(jp.group);
    std::copy(r, r + v.size(), v.data());
  }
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
    // The direction of the crossing, else the sign of g (unchanged when g is 0 or NaN).
    if (crossed[i] != 0)
      m = crossed[i] > 0 ? 1 : -1;
    else if (g[i] > 0 || g[i] < 0)
      m = g[i] > 0 ? 1 : -1;
    changed = changed || m != modes[i];
    modes[i] = m;
  }
  return changed;
}

}  // namespace blocksim
