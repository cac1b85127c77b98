#include "blocks/sine.hpp"

#include <cmath>

namespace blocksim::blocks {

Sine::Sine(const Params& p) : amplitude_(p.vector("amplitude")) {
  const Eigen::Index n = amplitude_.size();
  const std::string why = "as many as amplitude, which has " + std::to_string(n);
  omega_ = p.vector_of_size("omega", static_cast<int>(n), why);
  phase_ = p.vector_of_size("phase", static_cast<int>(n), why);
  bias_ = p.vector_of_size("bias", static_cast<int>(n), why);
  declare_output("y", static_cast<int>(n), Feedthrough::none(), "len(amplitude)");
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
                                ParamSpec::vector("bias", 0.0, "offset")},
      BlockRole::source);
}

}  // namespace blocksim::blocks
