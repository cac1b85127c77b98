#include "framework/core/plugin.hpp"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>

#include "framework/core/diagnostics.hpp"

namespace blocksim {

std::string find_plugin(const std::string& name, const std::filesystem::path& base,
                        const std::vector<std::filesystem::path>& search) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (name.empty()) return {};
  const fs::path given = fs::path(name).is_absolute() ? fs::path(name) : base / name;
  if (fs::exists(given, ec)) return given.string();
  const fs::path file = fs::path(name).filename();
  for (const auto& dir : search)
    if (fs::exists(dir / file, ec) && !fs::is_directory(dir / file, ec)) return (dir / file).string();
  return {};
}

std::vector<std::filesystem::path> plugin_path_from_environment() {
  std::vector<std::filesystem::path> out;
  const char* env = std::getenv("BLOCKSIM_PLUGIN_PATH");
  if (!env) return out;
  std::string s(env);
  for (std::size_t start = 0; start <= s.size();) {
    const auto colon = s.find(':', start);
    const std::string part = s.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
    if (!part.empty()) out.emplace_back(part);
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  return out;
}

void load_plugin(const std::string& path, BlockRegistry& registry) {
  auto fail = [&](const std::string& why) { throw InputError("plugin " + path + ": " + why); };
  std::error_code ec;
  // Always a file path: a name without a slash ("libz.so.1") would make dlopen search the
  // system's library path instead of loading the file the user named.
  const std::filesystem::path absolute = std::filesystem::absolute(path, ec);
  if (path.empty() || ec || !std::filesystem::exists(absolute, ec))
    fail("no such file" + (path.find('/') == std::string::npos
                               ? std::string(" (plugin paths are files, relative to the working directory for "
                                             "--plugin and to the diagram's folder in a diagram, else looked up "
                                             "by file name in --plugin-path and BLOCKSIM_PLUGIN_PATH; never "
                                             "library names looked up on the system's search path)")
                               : std::string()));
  if (std::filesystem::is_directory(absolute, ec)) fail("is a directory, not a shared library");
  if (!std::filesystem::is_regular_file(absolute, ec)) fail("is not a regular file");
  const std::string canonical = std::filesystem::canonical(absolute, ec).string();
  if (ec || canonical.empty() || canonical[0] != '/') fail("cannot be resolved to an absolute path");
  if (registry.has_plugin(canonical)) return;
  // RTLD_NOW: an unresolved symbol fails here, not in the middle of a simulation.
  void* handle = dlopen(canonical.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* e = dlerror();
    fail(std::string("cannot be loaded as a shared library: ") + (e ? e : "unknown error"));
  }
  std::shared_ptr<void> library(handle, [](void* h) { dlclose(h); });
  dlerror();
  using Entry = const PluginApi* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(handle, "blocksim_plugin"));
  if (!entry) fail("has no entry point blocksim_plugin (define it with BLOCKSIM_PLUGIN(name, register_function))");
  const PluginApi* api = entry();
  if (!api || !api->register_blocks) fail("its entry point returned no registration function");
  if (api->api_version != BLOCKSIM_PLUGIN_API_VERSION)
    fail("was built for plugin API version " + std::to_string(api->api_version) + ", this blocksim has version " +
         std::to_string(BLOCKSIM_PLUGIN_API_VERSION) + "; rebuild it against this blocksim");
  // Register into a copy first: a failing plugin leaves the registry untouched.
  BlockRegistry staged;
  try {
    api->register_blocks(staged);
  } catch (const std::exception& e) {
    fail(std::string("threw while registering its blocks: ") + e.what());
  } catch (...) {
    fail("threw a non-standard exception while registering its blocks");
  }
  BlockRegistry merged = registry;
  for (const BlockType* t : staged.types()) {
    BlockType copy = *t;
    copy.origin = "plugin " + std::string(api->name ? api->name : "?") + " (" + canonical + ")";
    copy.library = library;
    try {
      merged.add(std::move(copy));
    } catch (const std::invalid_argument& e) {
      fail(e.what());
    }
  }
  merged.note_plugin(canonical);
  registry = std::move(merged);
}

}  // namespace blocksim
