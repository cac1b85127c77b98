// The flattened diagram written back as a diagram file (results' diagram.flat.json).
#pragma once

#include <nlohmann/json.hpp>

#include "framework/loader/diagram_spec.hpp"
#include "framework/solve/settings.hpp"

namespace blocksim {

// Every block a leaf block named by its place in the hierarchy ("controller/law"), every
// connection between leaf ports, the given simulation settings (the run's, after
// command-line overrides), the log, output, plots and absolute plugin paths, and
// "flattened": the files it was made from. Loading it runs the same blocks with the same
// wiring (its names may hold '/', allowed only in such files).
nlohmann::ordered_json flattened_diagram_json(const DiagramSpec& spec, const SimulationSettings& settings);

}  // namespace blocksim
