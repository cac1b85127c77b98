#include "app/run_description_of.hpp"

#include <algorithm>
#include <filesystem>

#include "framework/core/file_digest.hpp"
#include "framework/loader/flattened_diagram.hpp"
#include "framework/solve/discrete_block.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {

namespace fs = std::filesystem;

RunDescription describe_run(const LoadedDiagram& d, const std::string& file, const SimulationSettings& settings,
                            const std::vector<std::string>& plugins, const std::vector<std::string>& formats,
                            const std::optional<std::string>& compression, const std::string& format_option,
                            const std::string& compression_option) {
  RunDescription desc;
  desc.diagram_name = d.spec.name;
  desc.diagram_file = file;
  desc.diagram_text = d.spec.text;
  desc.settings = settings;
  desc.flat_diagram_text = flattened_diagram_json(d.spec, settings).dump(2) + "\n";
  desc.sources = d.spec.sources;
  for (const auto& p : plugins) {  // libraries loaded before the diagram
    std::error_code ec;
    const std::string c = fs::canonical(p, ec).string();
    desc.sources.push_back(SourceFile{"plugin", c, sha256_file_hex(c), fs::file_size(c, ec)});
  }
  for (const auto& f : formats.empty() ? d.spec.formats : formats) {
    if (results_file_name(f).empty())
      throw InputError(format_option + ": unknown format \"" + f + "\" (known: csv, hdf5, mat)");
    if (std::find(desc.formats.begin(), desc.formats.end(), f) == desc.formats.end()) desc.formats.push_back(f);
  }
  const std::string level = compression.value_or(d.spec.compression);
  desc.hdf5_gzip_level = parse_compression(level);
  if (desc.hdf5_gzip_level < 0)
    throw InputError(compression_option + ": expected none, gzip or gzip:N (N = 1..9), got \"" + level + "\"");
  if (desc.formats.empty()) desc.formats.push_back("csv");
  return desc;
}

std::string sampled_reference(const CompiledDiagram& d, const SimulationSettings& settings, double* period) {
  double ts = 0;
  for (int b = 0; b < d.num_blocks(); ++b)
    if (const auto* disc = dynamic_cast<const DiscreteBlock*>(&d.block(b)))
      ts = ts == 0 ? disc->sample_time().period : std::min(ts, disc->sample_time().period);
  if (period) *period = ts;
  if (ts <= 0) return "";
  SimulationSettings probe = settings;
  probe.solver.method = "rk4";
  probe.solver.dt = ts / 10;
  if (!fixed_step_sample_time_problem(probe, d).empty()) return "";
  return "rk4:dt=" + fmt_number(ts / 10);
}

LogSpec parse_log_entry(const std::string& entry, const std::string& option) {
  LogSpec l{entry, Origin(JsonPath::raw(option)), 0};
  if (const auto colon = entry.rfind(':'); colon != std::string::npos) {
    l.signal = entry.substr(0, colon);
    Diagnostics ignored;
    const nlohmann::json k = nlohmann::json::parse(entry.substr(colon + 1), nullptr, /*allow_exceptions=*/false);
    if (!read_every(k, JsonPath::raw(option), l.every, ignored))
      throw InputError(option + " " + entry + ": after the colon comes how often to log (a whole number >= 1)");
  }
  return l;
}

}  // namespace blocksim
