#include "app/commands/block_types.hpp"

#include <iomanip>
#include <ostream>

#include "framework/core/block.hpp"
#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/loader/schema.hpp"

namespace blocksim {

using nlohmann::json;

void print_block_types(const BlockRegistry& reg, const std::string& only, bool as_json, std::ostream& out) {
  json all = json::array();
  for (const BlockType* t : reg.types()) {
    if (!only.empty() && t->name != only) continue;
    json j = {{"type", t->name}, {"description", t->description}, {"origin", t->origin}};
    json params = json::array();
    json example = json::object();  // the parameters the ports below are for, beyond the defaults
    for (const auto& p : t->params) {
      json pj = {
          {"name", p.name}, {"type", p.describe_type()}, {"description", p.description}, {"schema", param_schema(p)}};
      pj["default"] = p.default_value ? *p.default_value : json(nullptr);
      if (!p.computed_default.empty()) pj["computed_default"] = p.computed_default;
      pj["required"] = p.required();
      if (p.example_value) {
        pj["example"] = *p.example_value;
        example[p.name] = *p.example_value;
      }
      params.push_back(pj);
    }
    j["params"] = params;
    // Ports with their sizes for the default parameters and the examples of those without
    // a fixed default.
    json inputs = json::array(), outputs = json::array();
    int states = 0;
    try {
      auto blk = t->make(Params::from_json(t->params, example));
      for (int i = 0; i < blk->num_inputs(); ++i) {
        const auto& p = blk->input_port(i);
        inputs.push_back({{"name", p.name}, {"size", p.size}, {"size_rule", p.doc}, {"optional", p.optional}});
      }
      for (int i = 0; i < blk->num_outputs(); ++i) {
        const auto& p = blk->output_port(i);
        json ft = json::array();
        for (int k : p.feedthrough) ft.push_back(blk->input_port(k).name);
        outputs.push_back({{"name", p.name}, {"size", p.size}, {"size_rule", p.doc}, {"feedthrough", ft}});
      }
      states = blk->num_states();
    } catch (const std::exception& e) {
      j["note"] = std::string("ports depend on required parameters: ") + e.what();
    }
    j["inputs"] = inputs;
    j["outputs"] = outputs;
    j["ports_for"] = example;
    // null: the block cannot be built without its required parameters (the note says why).
    j["states"] = j.contains("note") ? json(nullptr) : json(states);
    all.push_back(j);
  }
  print_type_entries(all, as_json, out);
}

json describe_subsystem(const DiagramForDrawing& d, const BlockRegistry& reg) {
  const DiagramSpec& spec = d.spec;
  json j = {{"type", spec.file}, {"description", spec.description}, {"origin", "subsystem file " + spec.file}};
  auto size_of = [&](const std::string& ref, bool output) {  // 0: no such port
    std::string bn, pn;
    if (!split_port_ref(ref, bn, pn)) return 0;
    for (std::size_t b = 0; b < d.wiring.names.size(); ++b) {
      if (d.wiring.names[b] != bn) continue;
      const Block& blk = *d.wiring.blocks[b];
      const int i = output ? blk.find_output(pn) : blk.find_input(pn);
      if (i >= 0) return output ? blk.output_port(i).size : blk.input_port(i).size;
    }
    return 0;
  };
  auto joined = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s;
  };
  json inputs = json::array(), outputs = json::array(), params = json::array();
  for (const auto& [name, ex] : spec.interface_inputs) {
    const int size = ex.targets.empty() ? 0 : size_of(ex.targets.front(), false);
    std::string rule = "feeds " + joined(ex.targets);
    if (!ex.default_source.empty()) rule += "; from " + ex.default_source + " when unconnected";
    inputs.push_back({{"name", name}, {"size", size}, {"size_rule", rule}, {"optional", !ex.default_source.empty()}});
  }
  for (const auto& [name, ex] : spec.interface_outputs) {
    outputs.push_back(
        {{"name", name}, {"size", size_of(ex.targets.front(), true)}, {"size_rule", "from " + ex.targets.front()}});
  }
  for (const auto& [name, ex] : spec.interface_params) {
    json pj = {{"name", name}, {"type", "?"}, {"description", "sets " + joined(ex.targets)}, {"required", false}};
    std::string bn, pn;
    if (!ex.targets.empty() && split_port_ref(ex.targets.front(), bn, pn)) {
      for (const auto& b : spec.blocks) {
        if (b.name != bn) continue;
        if (const BlockType* t = reg.find(b.type))
          for (const auto& ps : t->params)
            if (ps.name == pn) {
              pj["type"] = ps.describe_type();
              pj["description"] = ps.description + " (sets " + joined(ex.targets) + ")";
              pj["default"] = ps.default_value ? *ps.default_value : json(nullptr);
            }
        if (auto v = b.params.find(pn); v != b.params.end()) pj["default"] = *v;
      }
    }
    if (!pj.contains("default")) pj["default"] = nullptr;
    params.push_back(pj);
  }
  int states = 0;
  for (const auto& b : d.wiring.blocks) states += b->num_states();
  j["params"] = params;
  j["inputs"] = inputs;
  j["outputs"] = outputs;
  j["ports_for"] = json::object();
  j["states"] = states;
  return j;
}

void print_type_entries(const json& all, bool as_json, std::ostream& out) {
  if (as_json) {
    out << all.dump(2) << "\n";
    return;
  }
  for (const auto& j : all) {
    out << j["type"].get<std::string>() << " -- " << j["description"].get<std::string>() << "\n";
    if (j["origin"] != "built-in") out << "  from: " << j["origin"].get<std::string>() << "\n";
    auto ports = [&](const char* title, const json& list) {
      if (list.empty()) return;
      out << "  " << title << ":\n";
      for (const auto& p : list) {
        out << "    " << std::left << std::setw(12) << p["name"].get<std::string>() << " size " << p["size"].get<int>();
        if (!p["size_rule"].get<std::string>().empty()) out << " (" << p["size_rule"].get<std::string>() << ")";
        if (p.contains("optional") && p["optional"].get<bool>() &&
            p["size_rule"].get<std::string>().find("when unconnected") == std::string::npos)
          out << ", optional (zeros if unconnected)";
        if (p.contains("feedthrough")) {
          std::string ft;
          for (const auto& f : p["feedthrough"]) ft += (ft.empty() ? "" : ", ") + f.get<std::string>();
          out << (ft.empty() ? ", no feedthrough" : ", feedthrough from " + ft);
        }
        out << "\n";
      }
    };
    if (j.contains("note")) out << "  " << j["note"].get<std::string>() << "\n";
    if (!j["ports_for"].empty()) out << "  ports and states for " << j["ports_for"].dump() << ":\n";
    ports("inputs", j["inputs"]);
    ports("outputs", j["outputs"]);
    if (j["states"].is_null())
      out << "  states: set by its parameters\n";
    else
      out << "  states: " << j["states"].get<int>() << (j["ports_for"].empty() ? " (with default parameters)\n" : "\n");
    if (!j["params"].empty()) out << "  params:\n";
    for (const auto& p : j["params"]) {
      out << "    " << std::left << std::setw(12) << p["name"].get<std::string>() << " " << p["type"].get<std::string>()
          << ", "
          << (p["required"].get<bool>()        ? std::string("required")
              : p.contains("computed_default") ? "default " + p["computed_default"].get<std::string>()
                                               : "default " + p["default"].dump())
          << (p.contains("example") ? ", e.g. " + p["example"].dump() : "") << ": "
          << p["description"].get<std::string>() << "\n";
    }
    out << "\n";
  }
}

}  // namespace blocksim
