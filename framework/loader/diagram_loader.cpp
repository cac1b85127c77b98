#include "framework/loader/diagram_loader.hpp"

#include "framework/loader/overrides.hpp"

#include <system_error>

#include "framework/core/file_digest.hpp"
#include "framework/core/plugin.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {

namespace fs = std::filesystem;

namespace {
void apply_log_options(DiagramSpec& spec, const LoadOptions& options) {
  if (options.log) spec.log = *options.log;
  if (options.log_every) spec.log_every = *options.log_every;
}

// The registry extended with the diagram's own plugins (paths relative to the diagram),
// each recorded in spec.sources with its digest.
const BlockRegistry& with_plugins(DiagramSpec& spec, const BlockRegistry& registry, BlockRegistry& local,
                                  Diagnostics& diags, const std::vector<fs::path>& search) {
  if (spec.plugins.empty()) return registry;
  local = registry;
  for (const auto& p : spec.plugins) {
    fs::path file = find_plugin(p.file, spec.dir, search);
    if (file.empty()) {
      // A plugin of that file name given on the command line (--plugin) stands in for it.
      bool given = false;
      for (const auto& loaded : registry.plugins())
        given = given || fs::path(loaded).filename() == fs::path(p.file).filename();
      if (given) continue;
      std::string where = "next to the diagram";
      for (const auto& d : search) where += ", in " + d.string();
      report(diags, p.at,
             "plugin " + p.file + ": no such file (looked " + where +
                 "; --plugin FILE loads it from elsewhere, --plugin-path DIR or BLOCKSIM_PLUGIN_PATH adds folders)");
      continue;
    }
    try {
      load_plugin(file.string(), local);
      std::error_code ec;
      const std::string canonical = fs::canonical(file, ec).string();
      spec.sources.push_back({"plugin", canonical, sha256_file_hex(canonical), fs::file_size(canonical, ec)});
    } catch (const InputError& e) {
      for (const auto& d : e.diagnostics().items()) report(diags, p.at, d.message);
    }
  }
  return local;
}
}  // namespace

namespace {

// A problem of a parameter that --set wrote is said at the --set ("--set plant.m22=1:
// unknown parameter ..."), as --set's own problems are, rather than at a path in the file.
Diagnostics at_the_set(const Diagnostics& diags, const std::vector<std::pair<std::string, std::string>>& set_at) {
  if (set_at.empty()) return diags;
  Diagnostics out;
  for (Diagnostic d : diags.items()) {
    for (const auto& [path, where] : set_at)
      if (d.path == path ||
          (d.path.size() > path.size() && d.path.compare(0, path.size(), path) == 0 && d.path[path.size()] == '/')) {
        d.path = where + d.path.substr(path.size());
        break;
      }
    out.add(std::move(d));
  }
  return out;
}

// The load pipeline after reading: the command line's log options and overrides, the
// subsystems flattened, the diagram's plugins loaded, the diagram built and its settings
// checked against it. `where` names the file in the error.
LoadedDiagram finish_loading(DiagramSpec spec, Diagnostics& diags, const BlockRegistry& registry,
                             const LoadOptions& options, const std::string& where) {
  throw_if_stopped(options.stop, "reading the diagram");
  LoadedDiagram out;
  out.spec = std::move(spec);
  apply_log_options(out.spec, options);
  if (diags.empty()) apply_overrides(out.spec, options.set, diags);  // a file that does not parse: its errors first
  // Flattened even after parse errors, so that the checks that follow see the subsystems'
  // blocks and do not report references to them as follow-on errors.
  flatten_subsystems(out.spec, diags, options);
  BlockRegistry local;
  const BlockRegistry& reg = with_plugins(out.spec, registry, local, diags, options.plugin_path);
  if (diags.empty())
    out.diagram = build_diagram(out.spec, reg, diags, nullptr, options.stop);
  else if (!out.spec.name.empty() || !out.spec.blocks.empty())
    build_diagram(out.spec, reg, diags, nullptr, options.stop);
  if (out.diagram) {
    check_state_tolerances(out.spec.simulation, *out.diagram, diags);
    if (const std::string why = fixed_step_sample_time_problem(out.spec.simulation, *out.diagram); !why.empty())
      diags.error("/simulation/dt", why);
  }
  if (!diags.empty()) throw InputError(where, at_the_set(diags, out.spec.set_at));
  return out;
}

}  // namespace

LoadedDiagram load_diagram(const std::string& path, const BlockRegistry& registry, const LoadOptions& options) {
  Diagnostics diags;
  DiagramSpec spec = read_diagram_file(path, diags, options.file_cache.get());
  return finish_loading(std::move(spec), diags, registry, options, path);
}

LoadedDiagram load_diagram_text(const std::string& text, const BlockRegistry& registry, const std::string& file,
                                const LoadOptions& options) {
  Diagnostics diags;
  DiagramSpec spec = parse_diagram(text, file, diags);
  std::error_code ec;
  spec.dir = fs::absolute(fs::path(file), ec).lexically_normal().parent_path();
  spec.sources.push_back({"diagram", file, sha256_hex(text), text.size()});
  resolve_model_files(spec, diags);
  return finish_loading(std::move(spec), diags, registry, options, file);
}

DiagramForDrawing load_for_drawing(const std::string& path, const BlockRegistry& registry, const LoadOptions& options) {
  Diagnostics diags;
  DiagramSpec spec = read_diagram_file(path, diags);
  if (diags.empty()) apply_overrides(spec, options.set, diags);
  if (diags.empty()) flatten_subsystems(spec, diags, options);
  if (!diags.empty()) throw InputError(path, diags);
  return drawing_of(std::move(spec), registry);
}

DiagramForDrawing drawing_of(DiagramSpec spec, const BlockRegistry& registry) {
  Diagnostics diags;
  DiagramForDrawing out;
  out.spec = std::move(spec);
  BlockRegistry local;
  const BlockRegistry& reg = with_plugins(out.spec, registry, local, diags, plugin_path_from_environment());
  if (!diags.empty()) throw InputError(out.spec.file, diags);
  build_diagram(out.spec, reg, out.problems, &out.wiring);
  for (const auto& t : out.wiring.types) {
    const BlockType* bt = reg.find(t);
    out.roles.push_back(bt ? bt->role : BlockRole::other);
  }
  return out;
}

}  // namespace blocksim
