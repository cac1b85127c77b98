#include "blocks/standard_blocks.hpp"

#include "blocks/arm/arm_blocks.hpp"
#include "blocks/discrete/discrete_blocks.hpp"
#include "blocks/equations/equation_blocks.hpp"
#include "blocks/generic/generic_blocks.hpp"

namespace blocksim {

void register_standard_blocks(BlockRegistry& r) {
  register_generic_blocks(r);
  register_equation_blocks(r);
  register_discrete_blocks(r);
  register_arm_blocks(r);
}

}  // namespace blocksim
