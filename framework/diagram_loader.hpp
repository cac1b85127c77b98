// Loading a diagram: JSON text -> DiagramSpec (schema checked) -> CompiledDiagram (blocks
// made, wiring resolved and checked, schedule computed). Every problem found is reported,
// not just the first, each with its JSON path (and line:column for syntax errors).
//
// The file format is documented in README.md ("Diagram format").
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "framework/compiled_diagram.hpp"
#include "framework/diagnostics.hpp"
#include "framework/registry.hpp"
#include "framework/settings.hpp"

namespace blocksim {

inline constexpr int kDiagramFormatVersion = 1;
inline constexpr int kMaxJsonDepth = 200;
// A diagram file's size and its number of JSON values are bounded before it is parsed
// (a parsed value takes 16 bytes and more): a 60 MB array is refused at once instead of
// taking gigabytes. Above any diagram: 1e5 switching times x 10 values are 1e6.
inline constexpr std::size_t kMaxDiagramBytes = 64u << 20;
inline constexpr std::size_t kMaxJsonValues = 2'000'000;

struct BlockSpec {
  std::string name, type;
  nlohmann::json params = nlohmann::json::object();
  bool valid = true;  // false when the entry itself is malformed
  std::string subsystem;  // a diagram file used as this block (flattened at load time)
  // Where the block came from, for messages: "/blocks/3" at the top level, or its name in
  // the hierarchy ("controller/estimator") when it came out of a subsystem.
  std::string where;
};

struct ConnectionSpec {
  std::string from, to;  // "block.port"
  std::string path;      // JSON path of the "to" endpoint
};

struct LogSpec {
  std::string signal;  // "block.port"
  std::string path;
  int every = 0;       // decimation (every k-th output time); 0: the diagram's output.every
};

// Checks and reads a decimation factor ("every"): a whole number from 1 to 1e9.
bool read_every(const nlohmann::json& j, const std::string& path, int& out, Diagnostics& diags);

// A file a diagram was made from: results record each with its SHA-256, so a results
// folder says which files (and which versions of them) made it.
struct SourceFile {
  std::string role;    // "diagram", "subsystem" or "plugin"
  std::string path;    // absolute (as given for a diagram passed as text)
  std::string sha256;  // lower-case hex; "" when the file could not be read again
  std::uintmax_t bytes = 0;
};

struct DiagramSpec {
  std::string file;  // for messages
  std::string text;  // the file's text as read (what was loaded; results record it)
  std::filesystem::path dir;  // folder of the file (relative paths in the diagram)
  std::string name, description;
  std::vector<BlockSpec> blocks;
  std::vector<ConnectionSpec> connections;
  SimulationSettings simulation;
  std::vector<LogSpec> log;  // empty: every output port
  // "output": result formats ("csv", "hdf5", "mat"; empty: the command line decides) and
  // the decimation of signals without their own "every".
  std::vector<std::string> formats;
  int log_every = 1;
  std::string compression = "none";  // of HDF5 files: "none", "gzip", "gzip:N"
  nlohmann::json plots = nlohmann::json::array();
  // Shared libraries to load, as given (relative to dir); after flattening also those of
  // the subsystems, as absolute paths.
  std::vector<LogSpec> plugins;
  std::vector<SourceFile> sources;  // the diagram file, then its subsystems and plugins
  // A subsystem's interface: exposed inputs (to inner input ports), outputs (from an inner
  // output port) and parameters (inner "block.param"), with the JSON path of each.
  struct Exposed {
    std::vector<std::string> targets;
    std::string path;
  };
  std::map<std::string, Exposed> interface_inputs, interface_outputs, interface_params;
  bool has_interface = false;
  bool flattened = false;  // a flattened diagram (see flattened_diagram_json): names may hold '/'
};

// What a diagram may pull in, and how much (see README, "Guarantees").
struct LoadOptions {
  // Subsystem files must be regular `.json` files under the top diagram's folder or under
  // one of these folders (after resolving `..` and symbolic links).
  std::vector<std::filesystem::path> include_paths;
  int max_subsystem_depth = 64;            // subsystems inside subsystems
  std::size_t max_blocks = 1'000'000;      // blocks after flattening
  // Command-line replacements of the diagram's "log" list and "output.every".
  std::optional<std::vector<LogSpec>> log;
  std::optional<int> log_every;
};

// Replaces every subsystem block by the blocks of its file (recursively), renaming them
// "<subsystem>/<inner>", applying parameter overrides and rewiring the exposed ports.
// Subsystem files come from the diagram's folder (spec.dir) and the options' include
// paths; include cycles, nesting depth and the total block count are checked.
void flatten_subsystems(DiagramSpec& spec, Diagnostics& diags, const LoadOptions& options = {});

// Reads and schema-checks a diagram file; problems go to `diags`.
DiagramSpec read_diagram_file(const std::string& path, Diagnostics& diags);
DiagramSpec parse_diagram(const std::string& text, const std::string& file, Diagnostics& diags);

// Makes the blocks and checks the wiring; nullptr when `diags` gained errors.
std::unique_ptr<CompiledDiagram> build_diagram(const DiagramSpec& spec,
                                               const BlockRegistry& registry, Diagnostics& diags);

struct LoadedDiagram {
  DiagramSpec spec;
  std::unique_ptr<CompiledDiagram> diagram;
};
// Everything above; throws InputError listing every problem.
LoadedDiagram load_diagram(const std::string& path, const BlockRegistry& registry,
                           const LoadOptions& options = {});
// `file` names the text in messages; relative paths in it are relative to its folder.
LoadedDiagram load_diagram_text(const std::string& text, const BlockRegistry& registry,
                                const std::string& file = "<text>", const LoadOptions& options = {});

// The flattened diagram as a diagram file: every block a leaf block named by its place in
// the hierarchy ("controller/law"), every connection between leaf ports, the given
// simulation settings (the run's, after command-line overrides), the log, output, plots
// and absolute plugin paths, and "flattened": the files it was made from. Loading it runs
// the same blocks with the same wiring (its names may hold '/', allowed only in such files).
nlohmann::ordered_json flattened_diagram_json(const DiagramSpec& spec, const SimulationSettings& settings);

// Splits "block.port"; false when malformed.
bool split_port_ref(const std::string& ref, std::string& block, std::string& port);

}  // namespace blocksim
