#include "blocks/zero_order_hold.hpp"

namespace blocksim::blocks {

namespace {
int size_of(const ZeroOrderHold::Settings& s) { return static_cast<int>(sized_initial(s.initial, s.size).size()); }
}  // namespace

ZeroOrderHold::ZeroOrderHold(const Settings& s)
    : DiscreteBlock(sample_time_of(s.sample_time), size_of(s), size_of(s), sized_initial(s.initial, s.size),
                    Eigen::VectorXd(), "size", "size") {}

void ZeroOrderHold::step(const Eigen::Ref<const Eigen::VectorXd>&, const Eigen::Ref<const Eigen::VectorXd>& u,
                         Eigen::Ref<Eigen::VectorXd>, Eigen::Ref<Eigen::VectorXd> y) const {
  y = u;
}

BlockType ZeroOrderHold::type() {
  ParamList<Settings> p;
  p.add(&Settings::sample_time, ParamSpec::vector("sample_time", std::nullopt, "Ts or [Ts, offset] [s]: hits at offset + k Ts"));
  p.add(&Settings::initial, ParamSpec::vector("initial", 0.0, "output before the first hit (number or vector)"));
  p.add(&Settings::size, ParamSpec::integer("size", 1, "signal size when initial is a number").at_least(1).at_most(1e6));
  return make_block_type<ZeroOrderHold>("zero_order_hold", "samples its input at each hit and holds it until the next",
                                        std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
