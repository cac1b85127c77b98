// Test plugin: the built-in state-space block under another name, so that a diagram using
// it can be compared bit for bit with the built-in block.
#include "blocks/generic/state_space.hpp"
#include "framework/core/plugin.hpp"

namespace {
void register_blocks(blocksim::BlockRegistry& r) {
  blocksim::BlockType t = blocksim::blocks::StateSpace::type();
  t.name = "plugin_state_space";
  t.description = "state_space, loaded from a plugin";
  r.add(std::move(t));
}
}  // namespace

BLOCKSIM_PLUGIN("good_plugin", register_blocks)
