// chirp: a swept-frequency cosine, as scipy.signal.chirp defines it:
//   y = amplitude cos(2 pi phase(t) + phi pi / 180), with the frequency f0 at t = 0 and
//   f1 at t = t1 (and on past t1 by the same law):
//     linear:       phase = f0 t + (f1 - f0) t^2 / (2 t1)
//     logarithmic:  phase = f0 t1 / ln(f1 / f0) ((f1 / f0)^(t / t1) - 1)   (f0, f1 > 0)
//   outputs: y (1), no inputs, no states.
#pragma once
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Chirp final : public Block {
 public:
  struct Settings {
    double f0, f1, t1, phi, amplitude;
    std::string method;
  };
  explicit Chirp(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  bool has_jacobian() const override { return true; }  // a source: every partial derivative is zero
  void calc_jacobian(const Context&, const BlockJacobian&) const override {}
  static BlockType type();

 private:
  double f0_, f1_, t1_, phi_, amplitude_;
  bool log_;
};

}  // namespace blocksim::blocks
