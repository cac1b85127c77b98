// Subsystems: a block whose "subsystem" is a diagram file with an "interface" is replaced
// by that file's blocks (recursively), renamed "<subsystem>/<inner>", with the instance's
// parameter overrides applied and the outer connections rewired through the exposed ports.
// The file's own plugins are added (relative to it) and the files read are recorded in
// spec.sources. Subsystem files come from the diagram's folder (spec.dir) and the options'
// include paths; include cycles, nesting depth and the total block count are checked.
#pragma once

#include "framework/core/diagnostics.hpp"
#include "framework/loader/diagram_spec.hpp"

namespace blocksim {

void flatten_subsystems(DiagramSpec& spec, Diagnostics& diags, const LoadOptions& options = {});

}  // namespace blocksim
