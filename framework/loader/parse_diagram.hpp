// Reading a diagram file: the JSON text (size, depth, duplicate keys, syntax) and its
// schema (sections, keys, types, names, settings, plots), into a DiagramSpec. Every problem
// found is reported with its JSON path (and line:column for syntax errors), not just the
// first. Nothing here knows the block types: build_diagram() checks those.
#pragma once

#include <nlohmann/json.hpp>

#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "framework/core/diagnostics.hpp"
#include "framework/core/text_file.hpp"
#include "framework/loader/diagram_spec.hpp"

namespace blocksim {

// Reads and schema-checks a diagram file (a regular file of at most kMaxDiagramBytes).
DiagramSpec read_diagram_file(const std::string& path, Diagnostics& diags);
// Files a block's parameters name ("file" of a {"type": "urdf"} model, of a {"type": "csv"}
// or {"type": "hdf5"} data file) are relative to the diagram's folder: made absolute
// (spec.dir) and recorded in spec.sources with their digest. A data file must be inside
// that folder (symbolic links followed): one outside is a problem at its "file".
void resolve_model_files(DiagramSpec& spec, Diagnostics& diags);
// The same of a text; `file` names it in messages.
DiagramSpec parse_diagram(const std::string& text, const std::string& file, Diagnostics& diags);

// The text as one JSON document blocksim may read: size, nesting depth and value-count
// limits, no duplicate keys, no NUL byte, valid syntax (line:column in the diagnostic).
bool parse_json_text(const std::string& text, nlohmann::json& j, Diagnostics& diags);

// Diagram files read and schema-checked once per path, then copied out: what a sweep's
// thousands of loads of one diagram share. Thread-safe. A file is read when first asked
// for; later changes to it are not seen (a sweep runs the diagram it started with).
class DiagramFileCache {
 public:
  DiagramSpec read(const std::string& path, Diagnostics& diags);

 private:
  std::mutex mu_;
  std::map<std::string, std::pair<DiagramSpec, Diagnostics>> files_;
};

// read_diagram_file through the cache when there is one.
DiagramSpec read_diagram_file(const std::string& path, Diagnostics& diags, DiagramFileCache* cache);

// Checks and reads a decimation factor ("every"): a whole number from 1 to 1e9.
bool read_every(const nlohmann::json& j, const JsonPath& path, int& out, Diagnostics& diags);

// Reports every key of `obj` not in `known` ("unknown <what> key", with a suggestion and the
// known keys), at its JSON path.
void check_keys(const nlohmann::json& obj, const JsonPath& path, const std::vector<std::string>& known,
                const char* what, Diagnostics& diags);

}  // namespace blocksim
