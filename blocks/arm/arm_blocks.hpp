// The arm blocks: the paper's control loop and its arms: plants, reference, observer, estimators, laws.
#pragma once

#include "framework/core/registry.hpp"

namespace blocksim {

void register_arm_blocks(BlockRegistry& r);

}  // namespace blocksim
