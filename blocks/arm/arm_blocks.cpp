#include "blocks/arm/arm_blocks.hpp"

#include "blocks/arm/computed_torque_law.hpp"
#include "blocks/arm/high_gain_observer.hpp"
#include "blocks/arm/nmpc_general_law.hpp"
#include "blocks/arm/reference.hpp"
#include "blocks/arm/rigid_arm.hpp"
#include "blocks/arm/sliding_mass.hpp"
#include "blocks/arm/two_link_arm.hpp"
#include "blocks/arm/uncertainty_estimator_45.hpp"
#include "blocks/arm/uncertainty_estimator_46.hpp"
#include "blocks/arm/uncertainty_estimator_49.hpp"

namespace blocksim {

void register_arm_blocks(BlockRegistry& r) {
  r.add(blocks::TwoLinkArm::type());
  r.add(blocks::RigidArm::type());
  r.add(blocks::Reference::type());
  r.add(blocks::HighGainObserver::type());
  r.add(blocks::UncertaintyEstimator49::type());
  r.add(blocks::UncertaintyEstimator46::type());
  r.add(blocks::UncertaintyEstimator45::type());
  r.add(blocks::NmpcLaw::type());
  r.add(blocks::NmpcGeneralLaw::type());
  r.add(blocks::FeedbackLinearizationLaw::type());
  r.add(blocks::SlidingMass::type());
}

}  // namespace blocksim
