// The equation blocks: expressions and ODEs written in the diagram (muParser).
#pragma once

#include "framework/core/registry.hpp"

namespace blocksim {

void register_equation_blocks(BlockRegistry& r);

}  // namespace blocksim
