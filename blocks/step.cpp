#include "blocks/step.hpp"

namespace blocksim::blocks {

Step::Step(const Params& p)
    : time_(p.number("time")), before_(p.vector("before")), after_(p.vector("after")) {
  if (before_.size() == 1 && after_.size() > 1) before_ = Eigen::VectorXd::Constant(after_.size(), before_[0]);
  if (after_.size() == 1 && before_.size() > 1) after_ = Eigen::VectorXd::Constant(before_.size(), after_[0]);
  if (before_.size() != after_.size())
    Params::fail("after", "before has " + std::to_string(before_.size()) + " elements, after has " +
                              std::to_string(after_.size()));
  declare_output("y", static_cast<int>(after_.size()), Feedthrough::none(), "len(after)");
}

void Step::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y = ctx.time() < time_ ? before_ : after_;
}

void Step::time_breakpoints(double, double, std::vector<double>& out) const { out.push_back(time_); }

BlockType Step::type() {
  return make_block_type<Step>("step", "step from `before` to `after` at t = time",
                               {ParamSpec::number("time", 1.0, "switching time [s]"),
                                ParamSpec::vector("before", 0.0, "value for t < time"),
                                ParamSpec::vector("after", 1.0, "value for t >= time")},
      BlockRole::source);
}

}  // namespace blocksim::blocks
