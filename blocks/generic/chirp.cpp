#include "blocks/generic/chirp.hpp"

#include <cmath>

namespace blocksim::blocks {

Chirp::Chirp(const Settings& s)
    : f0_(s.f0), f1_(s.f1), t1_(s.t1), phi_(s.phi), amplitude_(s.amplitude), log_(s.method == "logarithmic") {
  if (log_ && !(f0_ > 0)) reject(s.f0, "must be > 0 for the logarithmic sweep, got " + fmt_number(f0_));
  if (log_ && !(f1_ > 0)) reject(s.f1, "must be > 0 for the logarithmic sweep, got " + fmt_number(f1_));
  declare_output("y", 1, Feedthrough::none());
}

void Chirp::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const double t = ctx.time();
  double phase;
  if (!log_)
    phase = f0_ * t + 0.5 * (f1_ - f0_) * t * t / t1_;
  else if (f0_ == f1_)
    phase = f0_ * t;
  else
    phase = f0_ * t1_ / std::log(f1_ / f0_) * (std::pow(f1_ / f0_, t / t1_) - 1);
  y[0] = amplitude_ * std::cos(2 * M_PI * phase + phi_ * M_PI / 180);
}

BlockType Chirp::type() {
  ParamList<Settings> p;
  p.add(&Settings::f0, ParamSpec::number("f0", 0.1, "frequency at t = 0 [Hz]"));
  p.add(&Settings::f1, ParamSpec::number("f1", 10.0, "frequency at t = t1 [Hz]"));
  p.add(&Settings::t1, ParamSpec::number("t1", 10.0, "when the frequency is f1 [s]").positive());
  p.add(&Settings::method,
        ParamSpec::string("method", "linear", {"linear", "logarithmic"}, "how the frequency goes from f0 to f1"));
  p.add(&Settings::phi, ParamSpec::number("phi", -90.0, "phase offset [degrees] (-90: a sine that starts at 0)"));
  p.add(&Settings::amplitude, ParamSpec::number("amplitude", 1.0, "amplitude"));
  return make_block_type<Chirp>("chirp", "swept-frequency cosine (scipy.signal.chirp)", std::move(p),
                                BlockRole::source);
}

}  // namespace blocksim::blocks
