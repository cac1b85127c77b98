#include "blocks/generic/sine.hpp"

#include <cmath>

namespace blocksim::blocks {

Sine::Sine(const Settings& s) : amplitude_(s.amplitude) {
  const Eigen::Index n = amplitude_.size();
  const std::string why = "as many as amplitude, which has " + std::to_string(n);
  omega_ = broadcast(s.omega, static_cast<int>(n), why);
  phase_ = broadcast(s.phase, static_cast<int>(n), why);
  bias_ = broadcast(s.bias, static_cast<int>(n), why);
  declare_output("y", static_cast<int>(n), Feedthrough::none(), "len(amplitude)");
}

void Sine::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const double t = ctx.time();
  for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = amplitude_[i] * std::sin(omega_[i] * t + phase_[i]) + bias_[i];
}

BlockType Sine::type() {
  ParamList<Settings> p;
  p.add(&Settings::amplitude, ParamSpec::vector("amplitude", 1.0, "amplitude"));
  p.add(&Settings::omega, ParamSpec::vector("omega", 1.0, "angular frequency [rad/s]"));
  p.add(&Settings::phase, ParamSpec::vector("phase", 0.0, "phase [rad]"));
  p.add(&Settings::bias, ParamSpec::vector("bias", 0.0, "offset"));
  return make_block_type<Sine>("sine", "sine wave amplitude sin(omega t + phase) + bias", std::move(p),
                               BlockRole::source);
}

}  // namespace blocksim::blocks
