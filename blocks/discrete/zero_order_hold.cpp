#include "blocks/discrete/zero_order_hold.hpp"

namespace blocksim::blocks {

ZeroOrderHold::ZeroOrderHold(const Settings& s) : ZeroOrderHold(s, sized_initial(s.initial, s.size)) {}

ZeroOrderHold::ZeroOrderHold(const Settings& s, const Eigen::VectorXd& y0)
    : DiscreteBlock(sample_time_of(s.sample_time), static_cast<int>(y0.size()), static_cast<int>(y0.size()), y0,
                    Eigen::VectorXd(), "size", "size") {}

void ZeroOrderHold::step(const Context&, const Eigen::Ref<const Eigen::VectorXd>&,
                         const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd>,
                         Eigen::Ref<Eigen::VectorXd> y) const {
  y = u;
}

BlockType ZeroOrderHold::type() {
  ParamList<Settings> p;
  p.add(&Settings::sample_time, sample_time_param());
  p.add(&Settings::initial, ParamSpec::vector("initial", 0.0, "output before the first hit (number or vector)"));
  p.add(&Settings::size, signal_size_param());
  return make_block_type<ZeroOrderHold>("zero_order_hold", "samples its input at each hit and holds it until the next",
                                        std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
