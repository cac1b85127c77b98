// Block plugins: shared libraries that add block types to a registry.
//
// A plugin defines its block classes against the public API (block.hpp, params.hpp,
// registry.hpp) and exports one C entry point with BLOCKSIM_PLUGIN:
//
//   void register_my_blocks(blocksim::BlockRegistry& r) { r.add(MyBlock::type()); }
//   BLOCKSIM_PLUGIN("my_blocks", register_my_blocks)
//
// blocksim loads it with `--plugin PATH` or a diagram's "plugins" list, checks the API
// version the plugin was compiled against, then lets it register its types. A type made
// by a plugin keeps the library loaded for as long as the type or a block made from it
// exists.
#pragma once

#include <memory>
#include <filesystem>
#include <string>
#include <vector>

#include "framework/core/registry.hpp"

// Bumped whenever the block interface changes in a way a compiled plugin would notice.
#define BLOCKSIM_PLUGIN_API_VERSION 7

namespace blocksim {

struct PluginApi {
  int api_version;
  const char* name;
  void (*register_blocks)(BlockRegistry&);
};

// Loads the plugin at `path` into `registry`. Throws InputError, naming the file, when the
// file is missing or not a shared library, lacks the entry point, was built for another
// API version, registers a type name that is taken, or throws while registering -- and
// then leaves `registry` as it was.
void load_plugin(const std::string& path, BlockRegistry& registry);

// The plugin file `name` stands for: `name` relative to `base` when that file exists, else
// the first folder of `search` holding a file of its file name (--plugin-path, then
// BLOCKSIM_PLUGIN_PATH); "" when neither has it.
std::string find_plugin(const std::string& name, const std::filesystem::path& base,
                        const std::vector<std::filesystem::path>& search);
// The folders of BLOCKSIM_PLUGIN_PATH (colon-separated; empty entries skipped).
std::vector<std::filesystem::path> plugin_path_from_environment();

}  // namespace blocksim

#define BLOCKSIM_PLUGIN(NAME, REGISTER_FUNCTION)                                                   \
  extern "C" __attribute__((visibility("default"))) const blocksim::PluginApi* blocksim_plugin() { \
    static const blocksim::PluginApi api{BLOCKSIM_PLUGIN_API_VERSION, NAME, REGISTER_FUNCTION};    \
    return &api;                                                                                   \
  }
