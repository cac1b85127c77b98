// Block types and subsystem files described for `blocksim blocks` and `blocksim check`:
// ports with their sizes, parameters with types and defaults, as text or JSON.
#pragma once

#include <iosfwd>
#include <string>

#include <nlohmann/json.hpp>

namespace blocksim {

class BlockRegistry;
struct DiagramForDrawing;

// Every type of `reg` (or only the one named `only`): name, description, parameters, and
// the ports and states of a block made from the defaults and the parameters' examples.
nlohmann::json describe_block_types(const BlockRegistry& reg, const std::string& only);
// Prints them.
void print_block_types(const BlockRegistry& reg, const std::string& only, bool as_json, std::ostream& out);
// Prints them as the Markdown block reference (docs/reference/blocks.md).
void print_markdown_reference(const nlohmann::json& all, std::ostream& out);

// A subsystem file described like a block type: its exposed inputs and outputs with the
// sizes of the inner ports they stand for, its exposed parameters with the inner block's
// value (or default), type and description.
nlohmann::json describe_subsystem(const DiagramForDrawing& d, const BlockRegistry& reg);

// Prints descriptions made by the two above, as JSON or as text.
void print_type_entries(const nlohmann::json& all, bool as_json, std::ostream& out);

}  // namespace blocksim
