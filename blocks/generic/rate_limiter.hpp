// rate_limiter: y follows u with its slope limited to [falling, rising] (falling < 0 <
// rising), element-wise. inputs: u (size `size`); outputs: y, no direct feedthrough (y is
// a state, so a rate limiter in a loop never makes an algebraic loop).
//   A continuous rate limiter cannot see du/dt, so y is the state of a first-order lag with
//   a limited slope: y' = clamp((u - y) / time_constant, falling, rising). Within the limits
//   y tracks u a lag of time_constant behind (a ramp of slope s is followed s time_constant
//   below it); beyond them y moves at the limit rate exactly. A smaller time_constant tracks
//   closer and makes the loop stiffer (BDF takes it in its stride).
//   One mode per element (-1 falling at the limit, 0 tracking, +1 rising at the limit),
//   frozen between events; zero crossings locate where (u - y) / time_constant reaches
//   each limit. y starts at `initial`, or at u's value at the start when it is not given.
#pragma once
#include <optional>

#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class RateLimiter final : public Block {
 public:
  struct Settings {
    Eigen::VectorXd rising, falling;
    std::optional<Eigen::VectorXd> initial;
    double time_constant;
    int size;
  };
  explicit RateLimiter(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  Eigen::VectorXd rising_, falling_;
  double tau_;
  bool start_at_input_;
  int n_, u_;
};

}  // namespace blocksim::blocks
