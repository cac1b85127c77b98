// Compiling a flattened DiagramSpec: every block made through the registry (its parameters
// validated against the type's declarations), every connection resolved to ports and
// checked (sizes, inputs driven twice or not at all), algebraic loops found, the logged
// signals resolved; then the CompiledDiagram with its schedule.
#pragma once

#include <memory>

#include "framework/solve/compiled_diagram.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/loader/diagram_spec.hpp"
#include "framework/core/registry.hpp"

namespace blocksim {

// Makes the blocks and checks the wiring; nullptr when `diags` gained errors. With `keep`,
// the blocks made and the connections resolved are moved there instead, whatever the
// problems (for a drawing of a diagram that does not check), and nullptr is returned. A
// stop request ends it with Interrupted (checked per block made).
std::unique_ptr<CompiledDiagram> build_diagram(const DiagramSpec& spec, const BlockRegistry& registry,
                                               Diagnostics& diags, Wiring* keep = nullptr, StopToken stop = {});

}  // namespace blocksim
