// sliding_mass: a mass on a line with Coulomb and viscous friction.
//   inputs:  F (1) applied force [N], no feedthrough
//   outputs: x (1) position [m], v (1) velocity [m/s]
//   states:  x, v; initial values x0, v0
//
//   m v' = F - Fc sign(v) - Fv v
//
// The friction is the same stick-slip model as the arm's joints (blocks/model/stick_slip):
// it sticks while |F| <= Fc at rest. `friction`: "stick_slip" (events), "tanh", "sign".
#pragma once

#include "blocks/arm/model/stick_slip.hpp"
#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class SlidingMass final : public LeafBlock<SlidingMass> {
 public:
  struct Settings {
    double m, Fc, Fv, x0, v0;
    std::string friction;
    double v_eps;
  };
  explicit SlidingMass(const Settings& s);
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  double force(const Context& ctx, double v) const;
  void calc_x(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  void calc_v(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const;
  double m_, v_eps_;
  bool tanh_, events_;
  model::StickSlip friction_;
  int F_;
  Eigen::MatrixXd D_;
  struct Work {  // per run
    Work() : r(1), a(1), f(1), qd(1), friction(1) {}
    Eigen::VectorXd r, a, f, qd;
    model::StickSlip::Workspace friction;
  };
  ScratchIndex<Work> work_;
  double tanh_fc_ = 0.0;
};

}  // namespace blocksim::blocks
