#include "blocks/generic/piecewise_constant.hpp"

#include <algorithm>

namespace blocksim::blocks {

PiecewiseConstant::PiecewiseConstant(const Settings& s) : initial_(s.initial), values_(s.values) {
  const Eigen::VectorXd& t = s.times;
  if (values_.rows() != t.size())
    reject(s.values, "needs one row per switching time: " + std::to_string(t.size()) + " times, " +
                         std::to_string(values_.rows()) + " rows");
  if (initial_.size() == 1 && values_.cols() > 1) initial_ = Eigen::VectorXd::Constant(values_.cols(), initial_[0]);
  if (initial_.size() != values_.cols())
    reject(s.initial,
           "has " + std::to_string(initial_.size()) + " elements, values rows have " + std::to_string(values_.cols()));
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    if (i > 0 && !(t[i] > t[i - 1]))
      reject(s.times, "must increase strictly: times[" + std::to_string(i) + "] = " + fmt_number(t[i]) + " after " +
                          fmt_number(t[i - 1]));
    times_.push_back(t[i]);
  }
  declare_output("y", static_cast<int>(initial_.size()), Feedthrough::none(), "len(initial)");
}

void PiecewiseConstant::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  // The last switching time <= t, by bisection: a run over N switching times costs
  // O(N log N), not O(N^2).
  const auto it = std::upper_bound(times_.begin(), times_.end(), ctx.time());
  const auto k = static_cast<Eigen::Index>(it - times_.begin()) - 1;
  if (k < 0)
    y = initial_;
  else
    y = values_.row(k).transpose();
}

void PiecewiseConstant::time_breakpoints(double, double, std::vector<double>& out) const {
  out.insert(out.end(), times_.begin(), times_.end());
}

BlockType PiecewiseConstant::type() {
  using nlohmann::json;
  ParamList<Settings> p;
  p.add(&Settings::times, ParamSpec::vector("times", json::array({1.0}), "switching times [s], increasing"));
  p.add(&Settings::values, ParamSpec::matrix("values", json::array({json::array({1.0})}),
                                             "one row per switching time: the value from then on"));
  p.add(&Settings::initial, ParamSpec::vector("initial", 0.0, "value before the first switching time"));
  return make_block_type<PiecewiseConstant>("piecewise_constant",
                                            "constant on time intervals (e.g. a disturbance switched on and off)",
                                            std::move(p), BlockRole::source);
}

}  // namespace blocksim::blocks
