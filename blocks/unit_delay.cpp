#include "blocks/unit_delay.hpp"

namespace blocksim::blocks {

namespace {
Eigen::VectorXd initial_of(const UnitDelay::Settings& s) { return sized_initial(s.initial, s.size); }
int size_of(const UnitDelay::Settings& s) { return static_cast<int>(initial_of(s).size()); }
}  // namespace

// The discrete state is the input of the hit before: y_k = xd_k, xd_{k+1} = u_k.
UnitDelay::UnitDelay(const Settings& s)
    : DiscreteBlock(sample_time_of(s.sample_time), size_of(s), size_of(s), initial_of(s), initial_of(s), "size",
                    "size") {}

void UnitDelay::step(const Eigen::Ref<const Eigen::VectorXd>& xd, const Eigen::Ref<const Eigen::VectorXd>& u,
                     Eigen::Ref<Eigen::VectorXd> xd_next, Eigen::Ref<Eigen::VectorXd> y) const {
  y = xd;
  xd_next = u;
}

BlockType UnitDelay::type() {
  ParamList<Settings> p;
  p.add(&Settings::sample_time, ParamSpec::vector("sample_time", std::nullopt, "Ts or [Ts, offset] [s]: hits at offset + k Ts"));
  p.add(&Settings::initial, ParamSpec::vector("initial", 0.0, "output at the first hit and before it (number or vector)"));
  p.add(&Settings::size, ParamSpec::integer("size", 1, "signal size when initial is a number").at_least(1).at_most(1e6));
  return make_block_type<UnitDelay>("unit_delay", "y_k = u_(k-1): its input one sample period late, held between hits",
                                    std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
