// Loading a diagram: JSON text -> DiagramSpec (schema checked) -> subsystems flattened ->
// plugins loaded -> CompiledDiagram (blocks made, wiring resolved and checked, schedule
// computed). Every problem found is reported, not just the first, each with its JSON path
// (and line:column for syntax errors). Each job has its file in framework/loader/:
//
//   json_path        JsonPath (the one path syntax of messages) and Origin
//   diagram_spec     what a diagram file says, before any block is made
//   parse_diagram    text and schema checks -> DiagramSpec
//   plot_spec        the "plots" section's checks
//   overrides        --set NAME=VALUE applied to the spec
//   flatten_subsystems  subsystem files -> one flat DiagramSpec
//   build_diagram    blocks, wiring, algebraic loops -> CompiledDiagram
//   flattened_diagram   the flat spec written back as a diagram file
//
// The file format is documented in README.md ("Diagram format").
#pragma once

#include <memory>
#include <string>

#include "framework/solve/compiled_diagram.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/loader/build_diagram.hpp"
#include "framework/loader/diagram_spec.hpp"
#include "framework/loader/flatten_subsystems.hpp"
#include "framework/loader/flattened_diagram.hpp"
#include "framework/core/json_path.hpp"
#include "framework/loader/parse_diagram.hpp"
#include "framework/loader/plot_spec.hpp"
#include "framework/core/registry.hpp"

namespace blocksim {

struct LoadedDiagram {
  DiagramSpec spec;
  std::unique_ptr<CompiledDiagram> diagram;
};

// Everything above, with the diagram's own plugins (and its subsystems') loaded into a
// copy of `registry`; throws InputError listing every problem.
LoadedDiagram load_diagram(const std::string& path, const BlockRegistry& registry, const LoadOptions& options = {});
// `file` names the text in messages; relative paths in it are relative to its folder.
LoadedDiagram load_diagram_text(const std::string& text, const BlockRegistry& registry,
                                const std::string& file = "<text>", const LoadOptions& options = {});

// For a drawing: the file read and flattened (problems there throw InputError), the blocks
// made and connections resolved as far as they can be, and the problems building found
// (an algebraic loop, say), which a drawing shows rather than refuses.
struct DiagramForDrawing {
  DiagramSpec spec;
  Wiring wiring;
  std::vector<BlockRole> roles;  // of each block made (its type's role)
  Diagnostics problems;
};
DiagramForDrawing load_for_drawing(const std::string& path, const BlockRegistry& registry,
                                   const LoadOptions& options = {});
// The same of a spec already read and flattened (the one a run loaded: no file is re-read).
DiagramForDrawing drawing_of(DiagramSpec spec, const BlockRegistry& registry);

}  // namespace blocksim
