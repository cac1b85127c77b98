#include "blocks/generic/pid.hpp"

#include <limits>

#include "framework/solve/discrete_block.hpp"

namespace blocksim::blocks {

Pid::Pid(const Settings& s)
    : kp_(s.Kp),
      ki_(s.Ki),
      kd_(s.Kd),
      n_(s.N),
      lower_(s.lower.value_or(-std::numeric_limits<double>::infinity())),
      upper_(s.upper.value_or(std::numeric_limits<double>::infinity())),
      limited_(s.lower || s.upper) {
  if (limited_ && !(lower_ < upper_))
    reject(s.upper, "= " + fmt_number(upper_) + " must be above lower = " + fmt_number(lower_));
  const Eigen::VectorXd i0 = sized_initial(s.initial_integral, s.size);
  size_ = static_cast<int>(i0.size());
  e_ = declare_input("e", size_, "size");
  declare_output("u", size_, Feedthrough::of({e_}), "size");
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(2 * size_);
  x0.head(size_) = i0;
  declare_state(x0);
  // Element i reads e[i] and its own I[i], w[i] only.
  SparsityPattern xx, xu, yx;
  for (int i = 0; i < size_; ++i) {
    xx.emplace_back(size_ + i, size_ + i);
    xu.emplace_back(i, i);
    xu.emplace_back(size_ + i, i);
    yx.emplace_back(i, i);
    yx.emplace_back(i, size_ + i);
  }
  declare_sparsity(JacobianPart::dxdot_dx(), xx);
  declare_sparsity(JacobianPart::dxdot_du(e_), xu);
  declare_sparsity(JacobianPart::dy_dx(0), yx);
  declare_sparsity(JacobianPart::dy_du(0, e_), diagonal_pattern(size_));
  if (limited_) {
    declare_modes(Eigen::VectorXi::Zero(size_));
    std::vector<std::string> names;
    for (int i = 0; i < size_; ++i) {
      names.push_back("lower[" + std::to_string(i) + "]");
      names.push_back("upper[" + std::to_string(i) + "]");
    }
    declare_zero_crossings(std::move(names));
  }
}

double Pid::raw(const Context& ctx, Eigen::Index i) const {
  const double e = ctx.input(e_)[i];
  const auto x = ctx.state();
  return kp_ * e + ki_ * x[i] + kd_ * n_ * (e - x[size_ + i]);
}

void Pid::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  for (Eigen::Index i = 0; i < size_; ++i) {
    const int m = limited_ ? ctx.mode(static_cast<int>(i)) : 0;
    y[i] = m < 0 ? lower_ : (m > 0 ? upper_ : raw(ctx, i));
  }
}

void Pid::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  const auto e = ctx.input(e_);
  const auto x = ctx.state();
  for (Eigen::Index i = 0; i < size_; ++i) {
    const int m = limited_ ? ctx.mode(static_cast<int>(i)) : 0;
    // Clamping: at a limit, the integral stops while the error pushes further into it.
    xdot[i] = (m > 0 && e[i] > 0) || (m < 0 && e[i] < 0) ? 0.0 : e[i];
    xdot[size_ + i] = n_ * (e[i] - x[size_ + i]);
  }
}

void Pid::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  for (Eigen::Index i = 0; i < size_; ++i) {
    const double r = raw(ctx, i);
    g[2 * i] = r - lower_;
    g[2 * i + 1] = r - upper_;
  }
}

bool Pid::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                       Eigen::Ref<Eigen::VectorXd>) const {
  if (!limited_) return false;
  const auto e = ctx.input(e_);
  bool changed = false;
  for (Eigen::Index i = 0; i < size_; ++i) {
    const double r = raw(ctx, i);
    int m;
    if (crossed[2 * i] != 0)
      m = crossed[2 * i] < 0 ? -1 : 0;
    else if (crossed[2 * i + 1] != 0)
      m = crossed[2 * i + 1] > 0 ? 1 : 0;
    // At a limit exactly (where an event left it), the output stays there only while the
    // error pushes into it: otherwise the integral turns back at once, and a zero crossing
    // starting at zero would not be seen.
    else if (r > upper_ || (r == upper_ && modes[i] > 0 && e[i] > 0))
      m = 1;
    else if (r < lower_ || (r == lower_ && modes[i] < 0 && e[i] < 0))
      m = -1;
    else
      m = 0;
    changed = changed || m != modes[i];
    modes[i] = m;
  }
  return changed;
}

// With the modes frozen: at a limit the output is constant, and I' is 0 while e pushes.
void Pid::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  const auto e = ctx.input(e_);
  auto xx = J.values(JacobianPart::dxdot_dx());
  auto xu = J.values(JacobianPart::dxdot_du(e_));
  auto yx = J.values(JacobianPart::dy_dx(0));
  auto yu = J.values(JacobianPart::dy_du(0, e_));
  for (Eigen::Index i = 0; i < size_; ++i) {
    const int m = limited_ ? ctx.mode(static_cast<int>(i)) : 0;
    xx[i] = -n_;
    xu[2 * i] = (m > 0 && e[i] > 0) || (m < 0 && e[i] < 0) ? 0.0 : 1.0;
    xu[2 * i + 1] = n_;
    yx[2 * i] = m == 0 ? ki_ : 0.0;
    yx[2 * i + 1] = m == 0 ? -kd_ * n_ : 0.0;
    yu[i] = m == 0 ? kp_ + kd_ * n_ : 0.0;
  }
}

BlockType Pid::type() {
  ParamList<Settings> p;
  p.add(&Settings::Kp, ParamSpec::number("Kp", 1.0, "proportional gain"));
  p.add(&Settings::Ki, ParamSpec::number("Ki", 0.0, "integral gain"));
  p.add(&Settings::Kd, ParamSpec::number("Kd", 0.0, "derivative gain"));
  p.add(&Settings::N,
        ParamSpec::number("N", 100.0, "derivative filter coefficient [1/s]: Kd N s / (s + N)").positive());
  p.add(&Settings::lower, ParamSpec::number("lower", std::nullopt, "lower output limit").defaults_to("none"));
  p.add(&Settings::upper, ParamSpec::number("upper", std::nullopt, "upper output limit").defaults_to("none"));
  p.add(&Settings::initial_integral, ParamSpec::vector("initial_integral", 0.0, "I at the start (number or vector)"));
  p.add(&Settings::size, signal_size_param());
  return make_block_type<Pid>("pid", "PID controller with filtered derivative, output limits and clamping anti-windup",
                              std::move(p), BlockRole::operator_);
}

}  // namespace blocksim::blocks
