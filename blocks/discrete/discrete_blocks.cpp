#include "blocks/discrete/discrete_blocks.hpp"

#include "blocks/discrete/band_limited_noise.hpp"
#include "blocks/discrete/discrete_integrator.hpp"
#include "blocks/discrete/discrete_pid.hpp"
#include "blocks/discrete/discrete_state_space.hpp"
#include "blocks/discrete/discrete_transfer_function.hpp"
#include "blocks/discrete/unit_delay.hpp"
#include "blocks/discrete/zero_order_hold.hpp"

namespace blocksim {

void register_discrete_blocks(BlockRegistry& r) {
  r.add(blocks::ZeroOrderHold::type());
  r.add(blocks::UnitDelay::type());
  r.add(blocks::DiscreteIntegrator::type());
  r.add(blocks::DiscreteStateSpace::type());
  r.add(blocks::DiscreteTransferFunction::type());
  r.add(blocks::DiscretePid::type());
  r.add(blocks::BandLimitedNoise::type());
}

}  // namespace blocksim
