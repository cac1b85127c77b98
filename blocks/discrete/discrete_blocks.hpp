// The discrete blocks: sampled at hits, held in between: holds, delays, discrete systems and PID, noise.
#pragma once

#include "framework/core/registry.hpp"

namespace blocksim {

void register_discrete_blocks(BlockRegistry& r);

}  // namespace blocksim
