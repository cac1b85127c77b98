#include "blocks/generic/generic_blocks.hpp"

#include "blocks/generic/constant.hpp"
#include "blocks/generic/demux.hpp"
#include "blocks/generic/from_file.hpp"
#include "blocks/generic/gain.hpp"
#include "blocks/generic/integrator.hpp"
#include "blocks/generic/mux.hpp"
#include "blocks/generic/pid.hpp"
#include "blocks/generic/piecewise_constant.hpp"
#include "blocks/generic/quantizer.hpp"
#include "blocks/generic/abs_block.hpp"
#include "blocks/generic/backlash.hpp"
#include "blocks/generic/dead_zone.hpp"
#include "blocks/generic/min_max.hpp"
#include "blocks/generic/rate_limiter.hpp"
#include "blocks/generic/selector.hpp"
#include "blocks/generic/sign_block.hpp"
#include "blocks/generic/chirp.hpp"
#include "blocks/generic/clock.hpp"
#include "blocks/generic/lookup_1d.hpp"
#include "blocks/generic/lookup_2d.hpp"
#include "blocks/generic/product.hpp"
#include "blocks/generic/pulse.hpp"
#include "blocks/generic/ramp.hpp"
#include "blocks/generic/relay.hpp"
#include "blocks/generic/switch_block.hpp"
#include "blocks/generic/saturation.hpp"
#include "blocks/generic/sine.hpp"
#include "blocks/generic/state_space.hpp"
#include "blocks/generic/step.hpp"
#include "blocks/generic/sum.hpp"
#include "blocks/generic/transfer_function.hpp"
#include "blocks/generic/transport_delay.hpp"
#include "blocks/generic/variable_delay.hpp"

namespace blocksim {

void register_generic_blocks(BlockRegistry& r) {
  r.add(blocks::Constant::type());
  r.add(blocks::Step::type());
  r.add(blocks::Sine::type());
  r.add(blocks::Gain::type());
  r.add(blocks::Sum::type());
  r.add(blocks::Mux::type());
  r.add(blocks::Demux::type());
  r.add(blocks::Saturation::type());
  r.add(blocks::Lookup1d::type());
  r.add(blocks::Lookup2d::type());
  r.add(blocks::Ramp::type());
  r.add(blocks::Pulse::type());
  r.add(blocks::Chirp::type());
  r.add(blocks::Clock::type());
  r.add(blocks::FromFile::type());
  r.add(blocks::Relay::type());
  r.add(blocks::Switch::type());
  r.add(blocks::Abs::type());
  r.add(blocks::Product::type());
  r.add(blocks::Sign::type());
  r.add(blocks::DeadZone::type());
  r.add(blocks::MinMax::type());
  r.add(blocks::Selector::type());
  r.add(blocks::RateLimiter::type());
  r.add(blocks::Backlash::type());
  r.add(blocks::TransportDelay::type());
  r.add(blocks::VariableDelay::type());
  r.add(blocks::Integrator::type());
  r.add(blocks::StateSpace::type());
  r.add(blocks::TransferFunction::type());
  r.add(blocks::Pid::type());
  r.add(blocks::Quantizer::type());
  r.add(blocks::PiecewiseConstant::type());
}

}  // namespace blocksim
