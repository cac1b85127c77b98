#include "framework/loader/overrides.hpp"

#include "framework/solve/settings.hpp"

namespace blocksim {

ValueOverride parse_override(const std::string& arg) {
  const auto eq = arg.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set \"" + arg +
                     "\": expected NAME=VALUE (block.param, instance/block.param or simulation.key)");
  ValueOverride o;
  o.text = arg;
  o.name = arg.substr(0, eq);
  const std::string text = arg.substr(eq + 1);
  o.value = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (o.value.is_discarded()) o.value = text;  // not JSON: a string (law.kind=quintic)
  return o;
}

namespace {

std::string block_list(const DiagramSpec& spec) {
  std::string list;
  for (const auto& b : spec.blocks)
    if (b.valid) list += (list.empty() ? "" : ", ") + b.name;
  return list.empty() ? "none" : list;
}

}  // namespace

void apply_overrides(DiagramSpec& spec, const std::vector<ValueOverride>& overrides, Diagnostics& diags) {
  // Simulation settings: the file's own "simulation" object with the overrides merged in,
  // read again (so that defaults that depend on others, such as the output interval, stay
  // defaults).
  nlohmann::json sim;
  bool sim_changed = false;
  for (const auto& o : overrides) {
    const std::string where = o.where();
    const auto dot = o.name.rfind('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == o.name.size()) {
      diags.error(where, "expected block.param, instance/block.param or simulation.key");
      continue;
    }
    const std::string target = o.name.substr(0, dot), key = o.name.substr(dot + 1);
    if (target == "simulation") {
      if (!sim_changed) {
        sim = spec.simulation_source.is_object() ? spec.simulation_source : nlohmann::json::object();
        sim_changed = true;
      }
      sim[key] = o.value;
      continue;
    }
    // In a flattened diagram block names are paths ("controller/law"), and '.' ends them.
    const auto slash = spec.flattened ? std::string::npos : target.find('/');
    const std::string block = slash == std::string::npos ? o.name.substr(0, o.name.find('.')) : target.substr(0, slash);
    const bool sampling_key = key == "sample_time" || key == "method" || key == "substeps";
    BlockSpec* b = nullptr;
    for (auto& bs : spec.blocks)
      if (bs.valid && bs.name == block) b = &bs;
    // A subsystem's sampling (sampled_subsystem.hpp): controller.sample_time=2e-4 samples it.
    const bool sets_sampling = sampling_key && o.name.find('.') == dot;
    auto set_sampling = [&](nlohmann::json& sampling) {
      if (!sampling.is_object()) sampling = nlohmann::json::object();
      sampling[key] = o.value;
    };
    if (!b && spec.flattened && sets_sampling) {
      // The sampling of a subsystem instance the flattened diagram records.
      SubsystemInstance* inst = nullptr;
      for (auto& in : spec.instances)
        if (in.name == block) inst = &in;
      if (inst) {
        set_sampling(inst->sampling);
        continue;
      }
    }
    if (!b) {
      std::vector<std::string> names;
      for (const auto& bs : spec.blocks)
        if (bs.valid) names.push_back(bs.name);
      names.emplace_back("simulation");
      diags.error(where, "no block named \"" + block + "\" in the diagram" + did_you_mean(block, names) +
                             " (blocks: " + block_list(spec) + ")");
      continue;
    }
    if (slash == std::string::npos && !b->subsystem.empty() && sets_sampling) {
      set_sampling(b->sampling);
      continue;
    }
    if (slash == std::string::npos) {
      // block.param, or block.param.key... inside an object parameter (vdp.constants.mu).
      const auto first = o.name.find('.');
      const std::string path = o.name.substr(first + 1);
      if (path.find('.') == std::string::npos) {
        b->params[key] = o.value;  // checked when the block (or the instance) is made
        spec.set_at.emplace_back((b->origin.path / "params" / key).str(), where);
        continue;
      }
      nlohmann::json* at = &b->params;
      std::string walked;
      bool ok = true;
      for (std::size_t start = 0; ok;) {
        const auto end = path.find('.', start);
        const std::string part = path.substr(start, end == std::string::npos ? std::string::npos : end - start);
        if (at->is_null()) *at = nlohmann::json::object();
        if (!at->is_object()) {
          diags.error(where, "\"" + block + "." + walked + "\" is " + std::string(at->type_name()) +
                                 ", not an object: there is no \"" + part + "\" in it");
          ok = false;
          break;
        }
        walked += (walked.empty() ? "" : ".") + part;
        at = &(*at)[part];
        if (end == std::string::npos) break;
        start = end + 1;
      }
      if (ok) {
        *at = o.value;
        spec.set_at.emplace_back((b->origin.path / "params" / path.substr(0, path.find('.'))).str(), where);
      }
    } else if (b->subsystem.empty()) {
      diags.error(where,
                  "\"" + block + "\" is a " + b->type + " block, not a subsystem: there is nothing inside it to set");
    } else {
      b->params[target.substr(slash + 1) + "." + key] = o.value;  // the instance's "inner.param"
      spec.set_at.emplace_back((b->origin.path / "params" / (target.substr(slash + 1) + "." + key)).str(), where);
    }
  }
  if (sim_changed) {
    Diagnostics d;
    const SimulationSettings s = read_simulation_settings(sim, "/simulation", d);
    for (const auto& item : d.items()) {
      // "/simulation/t_final" -> "--set simulation.t_final"
      std::string key = item.path.size() > 12 ? item.path.substr(12) : std::string();
      std::string at = "--set simulation" + (key.empty() ? std::string() : "." + key);
      for (const auto& o : overrides)
        if (o.name == "simulation." + key) at = o.where();
      diags.error(at, item.message);
    }
    if (d.empty()) spec.simulation = s;
  }
}

}  // namespace blocksim
