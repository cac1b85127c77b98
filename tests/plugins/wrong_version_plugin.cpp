// Test plugin: built for a future plugin API.
#include "framework/core/plugin.hpp"

namespace {
void register_blocks(blocksim::BlockRegistry&) {}
}  // namespace

extern "C" __attribute__((visibility("default"))) const blocksim::PluginApi* blocksim_plugin() {
  static const blocksim::PluginApi api{BLOCKSIM_PLUGIN_API_VERSION + 998, "wrong_version", register_blocks};
  return &api;
}
