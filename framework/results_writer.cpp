#include "framework/results_writer.hpp"

#include <charconv>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace blocksim {

namespace fs = std::filesystem;

void write_file_atomically(const fs::path& path, const std::string& text) {
  fs::path tmp = path;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) throw std::runtime_error("error while writing " + tmp.string());
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string() +
                                   ": " + ec.message());
}

namespace {
void append_number(std::string& out, double v) {
  char buf[32];
  // Shortest representation that reads back to the same double: exact and reproducible.
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}
}  // namespace

std::string signals_csv(const SimulationResult& r) {
  std::string out = "t";
  for (const auto& c : r.columns) out += "," + c;
  out += "\n";
  out.reserve(out.size() + r.rows() * (r.columns.size() + 1) * 12);
  const std::size_t w = r.columns.size();
  for (std::size_t i = 0; i < r.rows(); ++i) {
    append_number(out, r.times[i]);
    for (std::size_t c = 0; c < w; ++c) {
      out += ',';
      append_number(out, r.values[i * w + c]);
    }
    out += '\n';
  }
  return out;
}

nlohmann::json stats_json(const SimulationResult& r, const std::string& diagram_name,
                          const SimulationSettings& s) {
  nlohmann::json j;
  j["blocksim_version"] = BLOCKSIM_VERSION;
  j["diagram"] = diagram_name;
  j["solver"] = s.solver.to_json();
  j["t_start"] = s.t_start;
  j["t_final"] = s.t_final;
  j["output_interval"] = s.effective_output_interval();
  j["complete"] = r.complete;
  j["success"] = r.complete;
  j["reason"] = r.complete ? "" : r.failure;
  j["t_reached"] = r.t_reached;
  j["rows"] = r.rows();
  j["stats"] = r.stats.to_json();
  j["engine_rhs_evals"] = r.rhs_evals;
  nlohmann::json by_block = nlohmann::json::object();
  for (const auto& e : r.events) {
    if (e.count == 0) continue;
    auto& b = by_block[e.block];
    b["total"] = (b.contains("total") ? b["total"].get<long>() : 0L) + e.count;
    b["by_zero_crossing"][e.kind] = e.count;
  }
  j["events"] = {{"total", r.time_events + r.state_events},
                 {"time_events", r.time_events},
                 {"state_events", r.state_events},
                 {"by_block", by_block}};
  j["wall_time_s"] = r.wall_time;
  return j;
}

void write_results(const fs::path& dir, const SimulationResult& r, const std::string& diagram_name,
                   const SimulationSettings& s) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create " + dir.string() + ": " + ec.message());
  write_file_atomically(dir / "signals.csv", signals_csv(r));
  write_file_atomically(dir / "stats.json", stats_json(r, diagram_name, s).dump(2) + "\n");
}

}  // namespace blocksim
