#include "blocks/generic/constant.hpp"

namespace blocksim::blocks {

Constant::Constant(const Settings& s) : value_(s.value) {
  declare_output("y", static_cast<int>(value_.size()), Feedthrough::none(), "len(value)");
}

void Constant::calc_output(int, const Context&, Eigen::Ref<Eigen::VectorXd> y) const { y = value_; }

BlockType Constant::type() {
  ParamList<Settings> p;
  p.add(&Settings::value, ParamSpec::vector("value", 0.0, "the output value"));
  return make_block_type<Constant>("constant", "constant output y = value", std::move(p), BlockRole::source);
}

}  // namespace blocksim::blocks
