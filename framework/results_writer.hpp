// Writes a run's results: DIR/signals.csv and DIR/stats.json. Each file is written to a
// temporary name and renamed into place, so it appears complete or not at all.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>

#include "framework/settings.hpp"
#include "framework/simulator.hpp"

namespace blocksim {

// Writes text to path atomically (temporary file in the same folder, then rename).
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

std::string signals_csv(const SimulationResult& r);
nlohmann::json stats_json(const SimulationResult& r, const std::string& diagram_name,
                          const SimulationSettings& s);

// Creates `dir` if needed and writes both files. Throws std::runtime_error on I/O errors.
void write_results(const std::filesystem::path& dir, const SimulationResult& r,
                   const std::string& diagram_name, const SimulationSettings& s);

}  // namespace blocksim
