#include "blocks/discrete/discrete_integrator.hpp"

namespace blocksim::blocks {

namespace {
// The discrete state: [y_(k-1) (n), u_(k-1) (n), 1 before the first hit else 0].
Eigen::VectorXd state0(const Eigen::VectorXd& y0) {
  Eigen::VectorXd xd = Eigen::VectorXd::Zero(2 * y0.size() + 1);
  xd.head(y0.size()) = y0;
  xd[xd.size() - 1] = 1.0;
  return xd;
}
}  // namespace

DiscreteIntegrator::DiscreteIntegrator(const Settings& s) : DiscreteIntegrator(s, sized_initial(s.initial, s.size)) {}

DiscreteIntegrator::DiscreteIntegrator(const Settings& s, const Eigen::VectorXd& y0)
    : DiscreteBlock(sample_time_of(s.sample_time), static_cast<int>(y0.size()), static_cast<int>(y0.size()), y0,
                    state0(y0), "size", "size"),
      method_(s.method == "backward_euler" ? Method::backward_euler
              : s.method == "trapezoidal"  ? Method::trapezoidal
                                           : Method::forward_euler),
      kt_(s.k * period()),
      lower_(s.lower),
      upper_(s.upper),
      n_(static_cast<int>(y0.size())) {
  if (!(lower_ <= upper_)) reject(s.upper, fmt_number(upper_) + " is below lower = " + fmt_number(lower_));
  if (!((y0.array() >= lower_).all() && (y0.array() <= upper_).all()))
    reject(s.initial, "is outside [lower, upper] = [" + fmt_number(lower_) + ", " + fmt_number(upper_) + "]");
}

void DiscreteIntegrator::step(const Context&, const Eigen::Ref<const Eigen::VectorXd>& xd,
                              const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> xd_next,
                              Eigen::Ref<Eigen::VectorXd> y) const {
  const auto y_prev = xd.head(n_);
  const auto u_prev = xd.segment(n_, n_);
  const bool first = xd[2 * n_] != 0.0;
  auto acc = xd_next.head(n_);
  switch (method_) {
    case Method::forward_euler:  // y_k = y_(k-1) + K T u_(k-1): the state is y_k's successor
      y = y_prev;
      acc = (y_prev + kt_ * u).cwiseMax(lower_).cwiseMin(upper_);
      break;
    case Method::backward_euler:
      if (first)
        y = y_prev;
      else
        y = (y_prev + kt_ * u).cwiseMax(lower_).cwiseMin(upper_);
      acc = y;
      break;
    case Method::trapezoidal:
      if (first)
        y = y_prev;
      else
        y = (y_prev + 0.5 * kt_ * (u + u_prev)).cwiseMax(lower_).cwiseMin(upper_);
      acc = y;
      break;
  }
  xd_next.segment(n_, n_) = u;
  xd_next[2 * n_] = 0.0;
}

BlockType DiscreteIntegrator::type() {
  ParamList<Settings> p;
  p.add(&Settings::sample_time, sample_time_param());
  p.add(&Settings::initial, ParamSpec::vector("initial", 0.0, "y_0, the output at the first hit and before it"));
  p.add(&Settings::size, signal_size_param());
  p.add(&Settings::method,
        ParamSpec::string("method", "forward_euler", {"forward_euler", "backward_euler", "trapezoidal"},
                          "how u is summed between hits"));
  p.add(&Settings::k, ParamSpec::number("k", 1.0, "gain K"));
  p.add(&Settings::lower, ParamSpec::number("lower", -1e300, "lower limit of y (default: none)"));
  p.add(&Settings::upper, ParamSpec::number("upper", 1e300, "upper limit of y (default: none)"));
  return make_block_type<DiscreteIntegrator>("discrete_integrator",
                                             "sums K T u over the sample hits (forward / backward Euler, trapezoidal)",
                                             std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
