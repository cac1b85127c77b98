// The built-in block library.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim {

// Adds every built-in block type to `registry`.
void register_standard_blocks(BlockRegistry& registry);

}  // namespace blocksim
