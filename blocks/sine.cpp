#include "blocks/sine.hpp"

#include <cmath>

namespace blocksim::blocks {

namespace {
Eigen::VectorXd broadcast(Eigen::VectorXd v, Eigen::Index n, const char* name) {
  if (v.size() == 1 && n > 1) return Eigen::VectorXd::Constant(n, v[0]);
  if (v.size() != n)
    Params::fail(name, std::string(name) + " has " + std::to_string(v.size()) +
                           " elements, amplitude has " + std::to_string(n));
  return v;
}
}  // namespace

Sine::Sine(const Params& p) : amplitude_(p.vector("amplitude")) {
  const Eigen::Index n = amplitude_.size();
  omega_ = broadcast(p.vector("omega"), n, "omega");
  phase_ = broadcast(p.vector("phase"), n, "phase");
  bias_ = broadcast(p.vector("bias"), n, "bias");
  declare_output("y", static_cast<int>(n), {}, "len(amplitude)");
}

void Sine::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const double t = ctx.time();
  for (Eigen::Index i = 0; i < y.size(); ++i)
    y[i] = amplitude_[i] * std::sin(omega_[i] * t + phase_[i]) + bias_[i];
}

BlockType Sine::type() {
  return make_block_type<Sine>("sine", "sine wave amplitude sin(omega t + phase) + bias",
                               {ParamSpec::vector("amplitude", 1.0, "amplitude"),
                                ParamSpec::vector("omega", 1.0, "angular frequency [rad/s]"),
                                ParamSpec::vector("phase", 0.0, "phase [rad]"),
                                ParamSpec::vector("bias", 0.0, "offset")});
}

}  // namespace blocksim::blocks
