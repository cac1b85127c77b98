#include "blocks/generic/ramp.hpp"

namespace blocksim::blocks {

Ramp::Ramp(const Settings& s) : slope_(s.slope), offset_(s.offset), start_(s.start) {
  if (offset_.size() == 1 && slope_.size() > 1) offset_ = Eigen::VectorXd::Constant(slope_.size(), offset_[0]);
  if (slope_.size() == 1 && offset_.size() > 1) slope_ = Eigen::VectorXd::Constant(offset_.size(), slope_[0]);
  if (slope_.size() != offset_.size())
    reject(s.offset, "has " + std::to_string(offset_.size()) + " elements, slope has " + std::to_string(slope_.size()));
  declare_output("y", static_cast<int>(slope_.size()), Feedthrough::none(), "len(slope)");
}

void Ramp::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const double t = ctx.time();
  if (t < start_)
    y = offset_;
  else
    y = offset_ + slope_ * (t - start_);
}

void Ramp::time_breakpoints(double t0, double t1, std::vector<double>& out) const {
  if (start_ > t0 && start_ < t1) out.push_back(start_);
}

BlockType Ramp::type() {
  ParamList<Settings> p;
  p.add(&Settings::slope, ParamSpec::vector("slope", 1.0, "rate of change from `start` on [1/s]"));
  p.add(&Settings::start, ParamSpec::number("start", 0.0, "when the ramp starts [s]"));
  p.add(&Settings::offset, ParamSpec::vector("offset", 0.0, "the value before it starts"));
  return make_block_type<Ramp>("ramp", "ramp: offset, then offset + slope (t - start)", std::move(p),
                               BlockRole::source);
}

}  // namespace blocksim::blocks
