#include "blocks/standard_blocks.hpp"

#include "blocks/constant.hpp"
#include "blocks/feedback_linearization_law.hpp"
#include "blocks/high_gain_observer.hpp"
#include "blocks/nmpc_general_law.hpp"
#include "blocks/nmpc_law.hpp"
#include "blocks/piecewise_constant.hpp"
#include "blocks/reference.hpp"
#include "blocks/rigid_arm.hpp"
#include "blocks/two_link_arm.hpp"
#include "blocks/uncertainty_estimator_45.hpp"
#include "blocks/uncertainty_estimator_49.hpp"
#include "blocks/demux.hpp"
#include "blocks/band_limited_noise.hpp"
#include "blocks/discrete_integrator.hpp"
#include "blocks/discrete_pid.hpp"
#include "blocks/discrete_transfer_function.hpp"
#include "blocks/discrete_state_space.hpp"
#include "blocks/expression.hpp"
#include "blocks/ode.hpp"
#include "blocks/gain.hpp"
#include "blocks/integrator.hpp"
#include "blocks/mux.hpp"
#include "blocks/pid.hpp"
#include "blocks/quantizer.hpp"
#include "blocks/saturation.hpp"
#include "blocks/sine.hpp"
#include "blocks/sliding_mass.hpp"
#include "blocks/state_space.hpp"
#include "blocks/step.hpp"
#include "blocks/sum.hpp"
#include "blocks/transfer_function.hpp"
#include "blocks/unit_delay.hpp"
#include "blocks/zero_order_hold.hpp"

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
  r.add(blocks::TransferFunction::type());
  r.add(blocks::Pid::type());
  r.add(blocks::Quantizer::type());
  r.add(blocks::Expression::type());
  r.add(blocks::Ode::type());
  // Discrete time: sampled at hits, held in between.
  r.add(blocks::ZeroOrderHold::type());
  r.add(blocks::UnitDelay::type());
  r.add(blocks::DiscreteIntegrator::type());
  r.add(blocks::DiscreteStateSpace::type());
  r.add(blocks::DiscreteTransferFunction::type());
  r.add(blocks::DiscretePid::type());
  r.add(blocks::BandLimitedNoise::type());
  // The paper's control loop.
  r.add(blocks::TwoLinkArm::type());
  r.add(blocks::RigidArm::type());
  r.add(blocks::PiecewiseConstant::type());
  r.add(blocks::Reference::type());
  r.add(blocks::HighGainObserver::type());
  r.add(blocks::UncertaintyEstimator49::type());
  r.add(blocks::UncertaintyEstimator45::type());
  r.add(blocks::NmpcLaw::type());
  r.add(blocks::NmpcGeneralLaw::type());
  r.add(blocks::FeedbackLinearizationLaw::type());
  r.add(blocks::SlidingMass::type());
}

}  // namespace blocksim
