#include "blocks/equations/equation_blocks.hpp"

#include "blocks/equations/expression.hpp"
#include "blocks/equations/ode.hpp"

namespace blocksim {

void register_equation_blocks(BlockRegistry& r) {
  r.add(blocks::Expression::type());
  r.add(blocks::Ode::type());
}

}  // namespace blocksim
