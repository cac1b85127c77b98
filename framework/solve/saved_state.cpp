#include "framework/solve/saved_state.hpp"

#include <cmath>
#include <string>

#include "framework/core/json_path.hpp"
#include "framework/solve/compiled_diagram.hpp"

namespace blocksim {

using nlohmann::json;

json saved_state_json(const CompiledDiagram& d, double t, const Eigen::VectorXd& x, const std::vector<int>& modes,
                      bool complete) {
  json blocks = json::object();
  for (int b = 0; b < d.num_blocks(); ++b) {
    const Block& blk = d.block(b);
    const int nx = blk.num_states(), nm = blk.num_modes();
    if (nx == 0 && nm == 0) continue;
    json e = {{"type", d.block_type(b)}};
    if (nx > 0 && x.size() == d.size()) {
      const double* p = x.data() + d.state_offset(b);
      e["x"] = std::vector<double>(p, p + nx);
    }
    if (nm > 0 && static_cast<int>(modes.size()) == d.num_modes()) {
      const int* p = modes.data() + d.mode_offset(b);
      e["modes"] = std::vector<int>(p, p + nm);
    }
    blocks[d.block_name(b)] = std::move(e);
  }
  return {{"blocksim_state", 1}, {"diagram", d.name()}, {"t", t}, {"complete", complete}, {"blocks", blocks}};
}

bool read_saved_state(const json& j, const CompiledDiagram& d, SavedState& out, Diagnostics& diags) {
  const std::size_t before = diags.size();
  if (!j.is_object() || !j.contains("blocksim_state")) {
    diags.error("", "not a saved state (blocksim writes them as final_state.json: \"blocksim_state\" is missing)");
    return false;
  }
  out.complete = j.value("complete", false);
  if (j["blocksim_state"] != 1) diags.error("/blocksim_state", "version " + j["blocksim_state"].dump() + ", 1 is read");
  if (!j.contains("t") || !j["t"].is_number() || !std::isfinite(j["t"].get<double>()))
    diags.error("/t", "must be a finite number (the time of the state)");
  else
    out.t = j["t"].get<double>();
  if (const auto g = j.find("step_grid"); g != j.end()) {
    const auto finite = [&](const char* key) {
      return g->is_object() && g->contains(key) && (*g)[key].is_number() && std::isfinite((*g)[key].get<double>());
    };
    if (!finite("origin") || !finite("dt") || !((*g)["dt"].get<double>() > 0))
      diags.error("/step_grid", "must be {\"origin\": t, \"dt\": step > 0} (a fixed-step run's steps)");
    else {
      out.grid_origin = (*g)["origin"].get<double>();
      out.grid_dt = (*g)["dt"].get<double>();
    }
  }
  if (!j.contains("blocks") || !j["blocks"].is_object()) {
    diags.error("/blocks", "must be an object: block name -> {\"x\", \"modes\"}");
    return false;
  }
  const json& blocks = j["blocks"];
  out.x.resize(d.size());
  d.initial_state(out.x);
  out.modes.assign(static_cast<std::size_t>(d.num_modes()), 0);
  for (int b = 0; b < d.num_blocks(); ++b) {
    const Block& blk = d.block(b);
    const int nx = blk.num_states(), nm = blk.num_modes();
    if (nx == 0 && nm == 0) continue;
    const std::string& name = d.block_name(b);
    const std::string at = (JsonPath() / "blocks" / name).str();
    const auto it = blocks.find(name);
    if (it == blocks.end()) {
      diags.error("/blocks", "has no state for block \"" + name + "\" (" + d.block_type(b) + ", " + std::to_string(nx) +
                                 " states, " + std::to_string(nm) + " modes): was it saved from another diagram?");
      continue;
    }
    if (!it->is_object()) {
      diags.error(at, "must be an object {\"type\", \"x\", \"modes\"}");
      continue;
    }
    if (it->contains("type") && (*it)["type"] != d.block_type(b))
      diags.error(at + "/type", "is " + (*it)["type"].dump() + ", block \"" + name + "\" is a " + d.block_type(b));
    auto values = [&](const char* key, int n, auto put) {
      const json* v = it->contains(key) ? &(*it)[key] : nullptr;
      if (n == 0 && !v) return;
      if (!v || !v->is_array() || static_cast<int>(v->size()) != n) {
        diags.error(at + "/" + key, std::string(v && v->is_array() ? "has " + std::to_string(v->size()) : "needs") +
                                        " values, block \"" + name + "\" has " + std::to_string(n) + " " +
                                        (key[0] == 'x' ? "states" : "modes"));
        return;
      }
      for (int i = 0; i < n; ++i) put(at + "/" + key + "/" + std::to_string(i), (*v)[static_cast<std::size_t>(i)], i);
    };
    values("x", nx, [&](const std::string& p, const json& e, int i) {
      if (!e.is_number() || !std::isfinite(e.get<double>()))
        diags.error(p, "must be a finite number");
      else
        out.x[d.state_offset(b) + i] = e.get<double>();
    });
    values("modes", nm, [&](const std::string& p, const json& e, int i) {
      if (!e.is_number_integer())
        diags.error(p, "must be an integer");
      else
        out.modes[static_cast<std::size_t>(d.mode_offset(b) + i)] = e.get<int>();
    });
  }
  for (const auto& [name, v] : blocks.items())
    if (d.find_block(name) < 0)
      diags.error((JsonPath() / "blocks" / name).str(), "block \"" + name + "\" is not in the diagram");
  return diags.size() == before;
}

bool read_saved_state(const std::string& text, const CompiledDiagram& d, SavedState& out, Diagnostics& diags) {
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded()) {
    diags.error("", "not valid JSON");
    return false;
  }
  return read_saved_state(j, d, out, diags);
}

}  // namespace blocksim
