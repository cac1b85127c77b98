#include "blocks/generic/step.hpp"

namespace blocksim::blocks {

Step::Step(const Settings& s) : time_(s.time), before_(s.before), after_(s.after) {
  if (before_.size() == 1 && after_.size() > 1) before_ = Eigen::VectorXd::Constant(after_.size(), before_[0]);
  if (after_.size() == 1 && before_.size() > 1) after_ = Eigen::VectorXd::Constant(before_.size(), after_[0]);
  if (before_.size() != after_.size())
    reject(s.after, "has " + std::to_string(after_.size()) + " elements, before has " + std::to_string(before_.size()));
  declare_output("y", static_cast<int>(after_.size()), Feedthrough::none(), "len(after)");
}

void Step::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y = ctx.time() < time_ ? before_ : after_;
}

void Step::time_breakpoints(double, double, std::vector<double>& out) const { out.push_back(time_); }

BlockType Step::type() {
  ParamList<Settings> p;
  p.add(&Settings::time, ParamSpec::number("time", 1.0, "switching time [s]"));
  p.add(&Settings::before, ParamSpec::vector("before", 0.0, "value for t < time"));
  p.add(&Settings::after, ParamSpec::vector("after", 1.0, "value for t >= time"));
  return make_block_type<Step>("step", "step from `before` to `after` at t = time", std::move(p), BlockRole::source);
}

}  // namespace blocksim::blocks
