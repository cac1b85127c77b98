// A diagram as read from its file(s), before any block is made: what parse_diagram()
// produces, flatten_subsystems() rewrites and build_diagram() compiles. Every piece keeps
// where it was written (an Origin), so every message can point at it.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <optional>
#include <string>
#include <vector>

#include "framework/core/json_path.hpp"
#include "framework/core/stop.hpp"
#include "framework/core/text_file.hpp"
#include "framework/solve/settings.hpp"

namespace blocksim {

inline constexpr int kDiagramFormatVersion = 1;
inline constexpr int kMaxJsonDepth = 200;
// A diagram file's size and its number of JSON values are bounded before it is parsed
// (a parsed value takes 16 bytes and more): a 60 MB array is refused at once instead of
// taking gigabytes. Above any diagram: 1e5 switching times x 10 values are 1e6.
inline constexpr std::size_t kMaxDiagramBytes = kMaxTextFileBytes;
inline constexpr std::size_t kMaxJsonValues = 2'000'000;

struct BlockSpec {
  std::string name, type;
  nlohmann::json params = nlohmann::json::object();
  bool valid = true;      // false when the entry itself is malformed
  std::string subsystem;  // a diagram file used as this block (flattened at load time)
  // A subsystem's "sample_time", "method" and "substeps" as written (an object holding
  // those given; null: a continuous subsystem). See framework/solve/sampled_subsystem.hpp.
  nlohmann::json sampling;
  Origin origin;  // "/blocks/3", or that place in a subsystem file
};

struct ConnectionSpec {
  std::string from, to;   // "block.port"
  Origin from_at, to_at;  // ".../from" and ".../to" (or ".../to/1")
};

struct LogSpec {
  std::string signal;  // "block.port"
  Origin at;           // "/log/2", or the command-line option ("--log")
  int every = 0;       // decimation (every k-th output time); 0: the diagram's output.every
};

struct PluginSpec {
  std::string file;  // as given (relative to the diagram), or absolute
  Origin at;
};

// A file a diagram was made from: results record each with its SHA-256, so a results
// folder says which files (and which versions of them) made it.
struct SourceFile {
  std::string role;    // "diagram", "subsystem", "plugin", "urdf" or "data" (a CSV or HDF5 file)
  std::string path;    // absolute (as given for a diagram passed as text)
  std::string sha256;  // lower-case hex; "" when the file could not be read again
  std::uintmax_t bytes = 0;
};
// {"role", "path", "sha256", "bytes"}: how stats.json and diagram.flat.json list them.
template <class BasicJson>
void to_json(BasicJson& j, const SourceFile& f) {
  j = BasicJson{{"role", f.role}, {"path", f.path}, {"sha256", f.sha256}, {"bytes", f.bytes}};
}

// A subsystem instance, remembered after flattening (for drawings): its hierarchical
// name, its file and its exposed ports, as the inner ports (flattened names) they stand for.
struct SubsystemInstance {
  std::string name;  // "controller", "controller/law"
  std::string file;
  std::map<std::string, std::vector<std::string>> inputs;  // exposed input -> inner "block.port"s
  std::map<std::string, std::string> outputs;              // exposed output -> inner "block.port"
  Origin origin;            // where the instance is written (the block entry with "subsystem")
  nlohmann::json sampling;  // BlockSpec::sampling of the instance
};

struct DiagramSpec {
  // The parameters --set wrote (their JSON paths in this file) and the --set that wrote
  // each: a problem found there is said at the --set.
  std::vector<std::pair<std::string, std::string>> set_at;
  std::string file;           // for messages
  std::string text;           // the file's text as read (what was loaded; results record it)
  std::filesystem::path dir;  // folder of the file (relative paths in the diagram)
  std::string name, description;
  std::vector<BlockSpec> blocks;
  std::vector<ConnectionSpec> connections;
  SimulationSettings simulation;
  ReferenceSolution reference;       // "reference": a known solution at one instant
  nlohmann::json simulation_source;  // the file's "simulation" object as written (--set re-reads it)
  std::vector<LogSpec> log;          // empty: every output port
  // "output": result formats ("csv", "hdf5", "mat"; empty: the command line decides) and
  // the decimation of signals without their own "every".
  std::vector<std::string> formats;
  int log_every = 1;
  std::string compression = "none";                // of HDF5 files: "none", "gzip", "gzip:N"
  nlohmann::json plots = nlohmann::json::array();  // checked (plot_spec.hpp) but for signal names
  // Shared libraries to load, as given (relative to dir); after flattening also those of
  // the subsystems, as absolute paths.
  std::vector<PluginSpec> plugins;
  std::vector<SourceFile> sources;  // the diagram file, then its subsystems and plugins
  // A subsystem's interface: exposed inputs (to inner input ports), outputs (from an inner
  // output port) and parameters (inner "block.param"), with the JSON path of each.
  struct Exposed {
    std::vector<std::string> targets;
    JsonPath path;
    // Inputs only: the inner output that feeds the targets when the instance leaves this
    // input unconnected ({"to": ..., "default": "block.port"}); empty: it must be connected.
    std::string default_source;
  };
  std::map<std::string, Exposed> interface_inputs, interface_outputs, interface_params;
  bool has_interface = false;
  std::vector<SubsystemInstance> instances;  // filled by flatten_subsystems, outermost first
  // Inner inputs that the user of a subsystem file feeds: set when the file is checked on its
  // own (LoadOptions::as_subsystem), so that they are not reported as unconnected.
  std::map<std::string, Origin> free_inputs;  // inner "block.port" -> the exposed input's path
  bool as_subsystem = false;                  // checked as a subsystem: its interface's targets are checked too
  bool flattened = false;                     // a flattened diagram (see flattened_diagram_json): names may hold '/'
};

class DiagramFileCache;

// What a diagram may pull in, and how much (see README, "Guarantees").
// `--set NAME=VALUE` (loader/overrides.hpp).
struct ValueOverride {
  ValueOverride() = default;
  ValueOverride(std::string n, nlohmann::json v, std::string t = {})
      : name(std::move(n)), value(std::move(v)), text(std::move(t)) {}
  std::string name;  // "controller/law.K1"
  nlohmann::json value;
  std::string text;  // as given on the command line, "controller/law.K1=2" ("": not from there)
  // Where its problems are said: "--set controller/law.K1=2" (the command line), or
  // "set controller/law.K1=2" (a sweep spec's, Python's set=).
  std::string where() const { return text.empty() ? "set " + name + "=" + value.dump() : "--set " + text; }
};

struct LoadOptions {
  // Subsystem files must be regular `.json` files under the top diagram's folder or under
  // one of these folders (after resolving `..` and symbolic links).
  std::vector<std::filesystem::path> include_paths;
  int max_subsystem_depth = 64;        // subsystems inside subsystems
  std::size_t max_blocks = 1'000'000;  // blocks after flattening
  // Command-line replacements of the diagram's "log" list and "output.every".
  std::optional<std::vector<LogSpec>> log;
  std::optional<int> log_every;
  // A file with an "interface" is checked as a subsystem: its exposed inputs without a
  // default are fed by whoever uses it (no diagram is built).
  bool as_subsystem = false;
  // Values replaced before anything is checked (loader/overrides.hpp).
  std::vector<ValueOverride> set;
  // Folders a diagram's "plugins" entry is looked up in (by its file name) when it is not
  // next to the diagram: --plugin-path, then BLOCKSIM_PLUGIN_PATH.
  std::vector<std::filesystem::path> plugin_path;
  // Diagram and subsystem files read once and reused (a sweep loads one diagram thousands of
  // times); null: every load reads the files (parse_diagram.hpp).
  std::shared_ptr<DiagramFileCache> file_cache;
  // A stop request ends the load with Interrupted (checked per subsystem instance while
  // flattening and per block while building).
  StopToken stop;
};

// Splits "block.port"; false when malformed.
bool split_port_ref(const std::string& ref, std::string& block, std::string& port);

}  // namespace blocksim
