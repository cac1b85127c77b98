#include "blocks/constant.hpp"

namespace blocksim::blocks {

Constant::Constant(const Params& p) : value_(p.vector("value")) {
  declare_output("y", static_cast<int>(value_.size()), Feedthrough::none(), "len(value)");
}

void Constant::calc_output(int, const Context&, Eigen::Ref<Eigen::VectorXd> y) const { y = value_; }

BlockType Constant::type() {
  return make_block_type<Constant>("constant", "constant output y = value",
                                   {ParamSpec::vector("value", 0.0, "the output value")},
      BlockRole::source);
}

}  // namespace blocksim::blocks
