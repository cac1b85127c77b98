// discrete_integrator: y accumulates K T u over the hits t_k = offset + k T, held in
// between (framework/solve/discrete_block.hpp for the semantics). y_0 = initial, then
//   forward_euler:   y_k = y_(k-1) + K T u_(k-1)
//   backward_euler:  y_k = y_(k-1) + K T u_k
//   trapezoidal:     y_k = y_(k-1) + K T (u_k + u_(k-1)) / 2
// each clamped to [lower, upper] (the accumulator too: no wind-up beyond the limits).
//   inputs: u (size n); outputs: y (size n), no direct feedthrough between hits.
#pragma once
#include "framework/solve/discrete_block.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class DiscreteIntegrator final : public DiscreteBlock {
 public:
  struct Settings {
    Eigen::VectorXd sample_time;
    Eigen::VectorXd initial;
    Given<int> size;
    std::string method;
    double k = 1.0;
    double lower = 0.0, upper = 0.0;
  };
  explicit DiscreteIntegrator(const Settings& s);
  static BlockType type();

 private:
  enum class Method { forward_euler, backward_euler, trapezoidal };
  DiscreteIntegrator(const Settings& s, const Eigen::VectorXd& y0);
  void step(const Context& ctx, const Eigen::Ref<const Eigen::VectorXd>& xd, const Eigen::Ref<const Eigen::VectorXd>& u,
            Eigen::Ref<Eigen::VectorXd> xd_next, Eigen::Ref<Eigen::VectorXd> y) const override;
  Method method_;
  double kt_;
  double lower_, upper_;
  int n_;
};

}  // namespace blocksim::blocks
