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
