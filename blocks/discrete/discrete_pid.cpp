#include "blocks/discrete/discrete_pid.hpp"

#include <limits>

namespace blocksim::blocks {

namespace {
Eigen::VectorXd pid_initial_state(const Eigen::VectorXd& i0) {
  Eigen::VectorXd x(2 * i0.size());
  x << i0, Eigen::VectorXd::Zero(i0.size());
  return x;
}
}  // namespace

DiscretePid::DiscretePid(const Settings& s) : DiscretePid(s, sized_initial(s.initial_integral, s.size)) {}

DiscretePid::DiscretePid(const Settings& s, const Eigen::VectorXd& i0)
    : DiscreteBlock(sample_time_of(s.sample_time), {{"e", static_cast<int>(i0.size()), "size"}},
                    {{"u", static_cast<int>(i0.size()), "size"}}, Eigen::VectorXd::Zero(i0.size()),
                    pid_initial_state(i0)),
      kp_(s.Kp),
      ki_(s.Ki),
      kd_(s.Kd),
      n_(s.N),
      lower_(s.lower.value_or(-std::numeric_limits<double>::infinity())),
      upper_(s.upper.value_or(std::numeric_limits<double>::infinity())),
      size_(static_cast<int>(i0.size())) {
  if ((s.lower || s.upper) && !(lower_ < upper_))
    reject(s.upper, "= " + fmt_number(upper_) + " must be above lower = " + fmt_number(lower_));
}

void DiscretePid::step(const Context&, const Eigen::Ref<const Eigen::VectorXd>& xd,
                       const Eigen::Ref<const Eigen::VectorXd>& e, Eigen::Ref<Eigen::VectorXd> xd_next,
                       Eigen::Ref<Eigen::VectorXd> u) const {
  const double T = period();
  for (Eigen::Index i = 0; i < size_; ++i) {
    const double integral = xd[i], f = (xd[size_ + i] + T * n_ * e[i]) / (1 + T * n_);
    const double raw = kp_ * e[i] + ki_ * integral + kd_ * n_ * (e[i] - f);
    u[i] = std::min(std::max(raw, lower_), upper_);
    const bool pushing = (raw > upper_ && e[i] > 0) || (raw < lower_ && e[i] < 0);
    xd_next[i] = pushing ? integral : integral + T * e[i];
    xd_next[size_ + i] = f;
  }
}

BlockType DiscretePid::type() {
  ParamList<Settings> p;
  p.add(&Settings::Kp, ParamSpec::number("Kp", 1.0, "proportional gain"));
  p.add(&Settings::Ki, ParamSpec::number("Ki", 0.0, "integral gain"));
  p.add(&Settings::Kd, ParamSpec::number("Kd", 0.0, "derivative gain"));
  p.add(&Settings::N, ParamSpec::number("N", 100.0, "derivative filter coefficient [1/s]").positive());
  p.add(&Settings::lower, ParamSpec::number("lower", std::nullopt, "lower output limit").defaults_to("none"));
  p.add(&Settings::upper, ParamSpec::number("upper", std::nullopt, "upper output limit").defaults_to("none"));
  p.add(&Settings::initial_integral, ParamSpec::vector("initial_integral", 0.0, "I_0 (number or vector)"));
  p.add(&Settings::size, signal_size_param());
  p.add(&Settings::sample_time, sample_time_param());
  return make_block_type<DiscretePid>("discrete_pid",
                                      "discrete PID with filtered derivative, output limits and clamping anti-windup",
                                      std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
