#include "blocks/standard_blocks.hpp"

#include "blocks/constant.hpp"
#include "blocks/demux.hpp"
#include "blocks/gain.hpp"
#include "blocks/integrator.hpp"
#include "blocks/mux.hpp"
#include "blocks/saturation.hpp"
#include "blocks/sine.hpp"
#include "blocks/state_space.hpp"
#include "blocks/step.hpp"
#include "blocks/sum.hpp"

namespace blocksim {

void register_standard_blocks(BlockRegistry& r) {
  r.add(blocks::Constant::type());
  r.add(blocks::Step::type());
  r.add(blocks::Sine::type());
  r.add(blocks::Gain::type());
  r.add(blocks::Sum::type());
  r.add(blocks::Mux::type());
  r.add(blocks::Demux::type());
  r.add(blocks::Saturation::type());
  r.add(blocks::Integrator::type());
  r.add(blocks::StateSpace::type());
}

}  // namespace blocksim
