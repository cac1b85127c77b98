// The generic blocks: sources, gains, sums, continuous linear systems, PID, saturation.
#pragma once

#include "framework/core/registry.hpp"

namespace blocksim {

void register_generic_blocks(BlockRegistry& r);

}  // namespace blocksim
