// The JSON Schema (draft 2020-12) of diagram files, generated from the block types a
// registry holds: one `oneOf` branch per block type (its parameters with their types,
// ranges, defaults and documentation), one for subsystem blocks, and the connection, log,
// plot, plugin, interface and simulation sections. `blocksim schema` prints it; editors
// use it for completion and validation (README, "Editor support").
//
// The schema checks what can be checked without loading anything: names, types, shapes,
// ranges. The loader checks the rest (wiring, sizes, loops, matrices that must be
// positive definite) and is the authority: a file the schema accepts can still be a bad
// diagram, but every diagram the loader accepts passes the schema.
#pragma once

#include <nlohmann/json.hpp>

#include "framework/core/registry.hpp"

namespace blocksim {

nlohmann::json diagram_schema(const BlockRegistry& registry);

// The schema of one parameter (also used for `blocksim blocks --json`).
nlohmann::json param_schema(const ParamSpec& p);

}  // namespace blocksim
