// Test plugin: registers a type name the built-in library already has.
#include "blocks/generic/gain.hpp"
#include "framework/core/plugin.hpp"

namespace {
void register_blocks(blocksim::BlockRegistry& r) { r.add(blocksim::blocks::Gain::type()); }
}  // namespace

BLOCKSIM_PLUGIN("duplicate_plugin", register_blocks)
