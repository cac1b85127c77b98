#include "blocks/discrete/discrete_transfer_function.hpp"

#include "blocks/generic/transfer_function.hpp"

namespace blocksim::blocks {

DiscreteStateSpace::Settings DiscreteTransferFunction::state_space(const Settings& s) {
  sample_time_of(s.sample_time);  // its errors name this block's parameter
  Realization r = realize_transfer_function(s.num, s.den);
  return {r.A, r.B, r.C, r.D, Eigen::VectorXd::Zero(r.A.rows()), s.sample_time};
}

DiscreteTransferFunction::DiscreteTransferFunction(const Settings& s) : DiscreteStateSpace(state_space(s)) {}

BlockType DiscreteTransferFunction::type() {
  ParamList<Settings> p;
  p.add(&Settings::num,
        ParamSpec::vector("num", std::nullopt, "numerator [b0, ..., bm], descending powers of z").example({0.5}));
  p.add(&Settings::den,
        ParamSpec::vector("den", std::nullopt, "denominator [a0, ..., an], descending powers of z (n >= m)")
            .example({1.0, -0.5}));
  p.add(&Settings::sample_time, sample_time_param());
  return make_block_type<DiscreteTransferFunction>(
      "discrete_transfer_function", "SISO discrete transfer function num(z) / den(z) at each hit, held in between",
      std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
