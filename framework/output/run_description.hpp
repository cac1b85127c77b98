// What a results file says about the run that made it: the diagram (its name and the text
// that was loaded) and the settings. stats.json, the HDF5 attributes and the MAT file's
// info variable are all made from this and the SimulationResult.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "framework/solve/settings.hpp"

namespace blocksim {

struct SimulationResult;

struct RunDescription {
  std::string diagram_name;
  std::string diagram_file;  // as given on the command line
  std::string diagram_text;  // the file's text as it was loaded (not re-read later)
  SimulationSettings settings;
  std::vector<std::string> formats;  // "csv", "hdf5", "mat"
  int hdf5_gzip_level = 0;           // HDF5 compression: 0 none, 1-9 shuffle + deflate
  // The flattened diagram with the run's settings (flattened_diagram_json) and the files it
  // was made from ([{"role", "path", "sha256", "bytes"}]); empty: not written / none.
  std::string flat_diagram_text;
  nlohmann::json sources = nlohmann::json::array();
};

// The file a format is written to ("csv" -> "signals.csv", "hdf5" -> "signals.h5",
// "mat" -> "signals.mat"); empty for an unknown format. The one list of formats.
std::string results_file_name(const std::string& format);

// "none" -> 0, "gzip" -> 1 (fast), "gzip:N" -> N (1-9); -1 for anything else.
int parse_compression(const std::string& text);

// The contents of stats.json. Before the run ends (r == nullptr): "complete": false and
// "running": true, so a killed run's folder says it is incomplete.
nlohmann::json stats_json(const SimulationResult* r, const RunDescription& d);

}  // namespace blocksim
