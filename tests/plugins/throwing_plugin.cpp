// Test plugin: throws while registering.
#include <stdexcept>

#include "framework/core/plugin.hpp"

namespace {
void register_blocks(blocksim::BlockRegistry&) { throw std::runtime_error("license server unreachable"); }
}  // namespace

BLOCKSIM_PLUGIN("throwing_plugin", register_blocks)
