#include "blocks/generic/rate_limiter.hpp"

namespace blocksim::blocks {

RateLimiter::RateLimiter(const Settings& s)
    : tau_(s.time_constant),
      start_at_input_(!s.initial),
      n_(elementwise_size(s.size, {&s.rising, &s.falling, s.initial ? &*s.initial : &s.rising})) {
  rising_ = broadcast(s.rising, n_, "one per element");
  falling_ = broadcast(s.falling, n_, "one per element");
  for (int i = 0; i < n_; ++i) {
    if (!(rising_[i] > 0)) reject(s.rising, "[" + std::to_string(i) + "] = " + fmt_number(rising_[i]) + " must be > 0");
    if (!(falling_[i] < 0))
      reject(s.falling, "[" + std::to_string(i) + "] = " + fmt_number(falling_[i]) + " must be < 0 (a falling rate)");
  }
  u_ = declare_input("u", n_, "size");
  declare_output("y", n_, Feedthrough::none(), "size");
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(n_);
  if (s.initial) {
    if (s.initial->size() != 1 && s.initial->size() != n_)
      reject(s.initial, "must have 1 or " + std::to_string(n_) + " elements (one per element), got " +
                            std::to_string(s.initial->size()));
    x0 = broadcast(*s.initial, n_);
  }
  declare_state(x0);
  declare_sparsity(JacobianPart::dxdot_dx(), diagonal_pattern(n_));
  declare_sparsity(JacobianPart::dxdot_du(u_), diagonal_pattern(n_));
  declare_sparsity(JacobianPart::dy_dx(0), diagonal_pattern(n_));
  // Modes 0..n-1: the limit each element is at; mode n: 1 once the start has been seen
  // (y then set to u when `initial` is not given).
  declare_modes(Eigen::VectorXi::Zero(n_ + 1));
  std::vector<std::string> names;
  for (int i = 0; i < n_; ++i) {
    names.push_back("rising[" + std::to_string(i) + "]");
    names.push_back("falling[" + std::to_string(i) + "]");
  }
  declare_zero_crossings(std::move(names));
}

void RateLimiter::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { y = ctx.state(); }

void RateLimiter::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  const auto u = ctx.input(u_);
  const auto x = ctx.state();
  for (int i = 0; i < n_; ++i) {
    const int m = ctx.mode(i);
    xdot[i] = m > 0 ? rising_[i] : (m < 0 ? falling_[i] : (u[i] - x[i]) / tau_);
  }
}

void RateLimiter::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  const auto u = ctx.input(u_);
  const auto x = ctx.state();
  for (int i = 0; i < n_; ++i) {
    const double slope = (u[i] - x[i]) / tau_;
    g[2 * i] = slope - rising_[i];
    g[2 * i + 1] = slope - falling_[i];
  }
}

bool RateLimiter::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                               Eigen::Ref<Eigen::VectorXd> x) const {
  const auto u = ctx.input(u_);
  bool changed = false;
  if (modes[n_] == 0) {
    modes[n_] = 1;
    if (start_at_input_) x = u;
    changed = true;
  }
  for (int i = 0; i < n_; ++i) {
    const double slope = (u[i] - x[i]) / tau_;
    int m;
    // At a limit itself the crossing's direction decides; elsewhere the wanted slope does.
    if (crossed && crossed[2 * i] != 0)
      m = crossed[2 * i] > 0 ? 1 : 0;
    else if (crossed && crossed[2 * i + 1] != 0)
      m = crossed[2 * i + 1] < 0 ? -1 : 0;
    else if (slope > rising_[i])
      m = 1;
    else if (slope < falling_[i])
      m = -1;
    else  // within the limits, or at one where the mode it had stays (the rows after a crossing)
      m = (slope == rising_[i] && modes[i] > 0) || (slope == falling_[i] && modes[i] < 0) ? modes[i] : 0;
    changed = changed || m != modes[i];
    modes[i] = m;
  }
  return changed;
}

void RateLimiter::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  auto xx = J.values(JacobianPart::dxdot_dx());
  auto xu = J.values(JacobianPart::dxdot_du(u_));
  for (int i = 0; i < n_; ++i) {
    const bool tracking = ctx.mode(i) == 0;
    xx[i] = tracking ? -1.0 / tau_ : 0.0;
    xu[i] = tracking ? 1.0 / tau_ : 0.0;
  }
  J.values(JacobianPart::dy_dx(0)).setOnes();
}

BlockType RateLimiter::type() {
  ParamList<Settings> p;
  p.add(&Settings::rising, ParamSpec::vector("rising", 1.0, "largest rate of rise, > 0 (number or vector)"));
  p.add(&Settings::falling, ParamSpec::vector("falling", -1.0, "largest rate of fall, < 0 (number or vector)"));
  p.add(&Settings::time_constant,
        ParamSpec::number("time_constant", 1e-3, "lag of the tracking within the limits, s").positive());
  p.add(&Settings::initial,
        ParamSpec::vector("initial", std::nullopt, "y at the start (number or vector)").defaults_to("u at the start"));
  p.add(&Settings::size, ParamSpec::integer("size", 1, "signal size").at_least(1).at_most(1e6));
  return make_block_type<RateLimiter>("rate_limiter",
                                      "y follows u with a limited slope (first-order lag, events at the limits)",
                                      std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
