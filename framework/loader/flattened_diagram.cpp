#include "framework/loader/flattened_diagram.hpp"

namespace blocksim {

namespace fs = std::filesystem;

nlohmann::ordered_json flattened_diagram_json(const DiagramSpec& spec, const SimulationSettings& settings) {
  using ojson = nlohmann::ordered_json;
  ojson j;
  j["blocksim"] = kDiagramFormatVersion;
  j["name"] = spec.name;
  if (!spec.description.empty()) j["description"] = spec.description;
  j["flattened"] = spec.sources;
  ojson blocks = ojson::array();
  for (const auto& b : spec.blocks) {
    ojson e = {{"name", b.name}, {"type", b.type}};
    if (b.params.is_object() && !b.params.empty()) e["params"] = b.params;
    blocks.push_back(std::move(e));
  }
  j["blocks"] = blocks;
  ojson connections = ojson::array();
  for (const auto& c : spec.connections) connections.push_back({{"from", c.from}, {"to", c.to}});
  j["connections"] = connections;
  if (!spec.instances.empty()) {
    // The subsystem instances the blocks came from: their exposed ports (for drawings and
    // the names of a sampled subsystem's ports) and their sampling, which makes the flat
    // file run as the diagram did.
    ojson instances = ojson::array();
    for (const auto& inst : spec.instances) {
      ojson e = {{"name", inst.name}, {"file", inst.file}};
      ojson inputs = ojson::object(), outputs = ojson::object();
      for (const auto& [name, targets] : inst.inputs) inputs[name] = targets;
      for (const auto& [name, target] : inst.outputs) outputs[name] = target;
      e["inputs"] = inputs;
      e["outputs"] = outputs;
      if (inst.sampling.is_object())
        for (const auto& [key, value] : inst.sampling.items()) e[key] = value;
      instances.push_back(std::move(e));
    }
    j["subsystems"] = instances;
  }
  j["simulation"] = simulation_settings_json(settings);
  if (!spec.log.empty()) {
    ojson log = ojson::array();
    for (const auto& l : spec.log)
      log.push_back(l.every > 0 ? ojson{{"signal", l.signal}, {"every", l.every}} : ojson(l.signal));
    j["log"] = log;
  }
  ojson output = {{"every", spec.log_every}, {"compression", spec.compression}};
  if (!spec.formats.empty()) output["format"] = spec.formats;
  j["output"] = output;
  if (!spec.plots.empty()) j["plots"] = spec.plots;
  if (!spec.plugins.empty()) {
    ojson plugins = ojson::array();
    for (const auto& p : spec.plugins) {
      fs::path f(p.file);
      if (f.is_relative()) f = spec.dir / f;
      plugins.push_back(f.lexically_normal().string());
    }
    j["plugins"] = plugins;
  }
  return j;
}

}  // namespace blocksim
