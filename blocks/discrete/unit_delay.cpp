#include "blocks/discrete/unit_delay.hpp"

namespace blocksim::blocks {

UnitDelay::UnitDelay(const Settings& s) : UnitDelay(s, sized_initial(s.initial, s.size)) {}

// The discrete state is the input of the hit before: y_k = xd_k, xd_{k+1} = u_k.
UnitDelay::UnitDelay(const Settings& s, const Eigen::VectorXd& y0)
    : DiscreteBlock(sample_time_of(s.sample_time), static_cast<int>(y0.size()), static_cast<int>(y0.size()), y0, y0,
                    "size", "size") {}

void UnitDelay::step(const Context&, const Eigen::Ref<const Eigen::VectorXd>& xd,
                     const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> xd_next,
                     Eigen::Ref<Eigen::VectorXd> y) const {
  y = xd;
  xd_next = u;
}

BlockType UnitDelay::type() {
  ParamList<Settings> p;
  p.add(&Settings::sample_time, sample_time_param());
  p.add(&Settings::initial,
        ParamSpec::vector("initial", 0.0, "output at the first hit and before it (number or vector)"));
  p.add(&Settings::size, signal_size_param());
  return make_block_type<UnitDelay>("unit_delay", "y_k = u_(k-1): its input one sample period late, held between hits",
                                    std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
