#include "blocks/arm/sliding_mass.hpp"

#include <cmath>

namespace blocksim::blocks {

SlidingMass::SlidingMass(const Settings& s)
    : m_(s.m),
      v_eps_(s.v_eps),
      tanh_(s.friction == "tanh"),
      events_(s.friction == "stick_slip" && s.Fc > 0),
      friction_(Eigen::VectorXd::Constant(1, tanh_ ? 0.0 : s.Fc), Eigen::VectorXd::Constant(1, s.Fv)),
      D_(Eigen::MatrixXd::Constant(1, 1, s.m)) {
  work_ = declare_scratch([] { return Work(); });
  F_ = declare_input("F", 1);
  declare_output("x", 1, &SlidingMass::calc_x, Feedthrough::none(), "position [m]");
  declare_output("v", 1, &SlidingMass::calc_v, Feedthrough::none(), "velocity [m/s]");
  declare_state(Eigen::Vector2d(s.x0, s.v0));
  if (events_) {
    declare_modes(friction_.initial_modes(Eigen::VectorXd::Constant(1, s.v0)));
    declare_zero_crossings(friction_.zero_crossing_names("mass"));
  }
  tanh_fc_ = s.Fc;
  declare_sparsity(JacobianPart::dxdot_dx(), {{0, 1}, {1, 1}});
  declare_sparsity(JacobianPart::dxdot_du(F_), {{1, 0}});
  declare_sparsity(JacobianPart::dy_dx(0), {{0, 0}});
  declare_sparsity(JacobianPart::dy_dx(1), {{0, 1}});
}

void SlidingMass::calc_x(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { y[0] = ctx.state()[0]; }
void SlidingMass::calc_v(const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const { y[0] = ctx.state()[1]; }

double SlidingMass::force(const Context& ctx, double v) const {
  return ctx.input(F_)[0] - (tanh_ ? tanh_fc_ * std::tanh(v / v_eps_) : 0.0);
}

void SlidingMass::calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const {
  const auto x = ctx.state();
  const int mode = events_ ? ctx.mode(0) : 0;
  Work& w = ctx.scratch(work_);
  w.r[0] = force(ctx, x[1]);
  w.qd[0] = x[1];
  friction_.accelerations(D_, w.r, w.qd, events_ ? &mode : nullptr, w.a, w.f, w.friction);
  xdot[0] = events_ && mode == 0 ? 0.0 : x[1];
  xdot[1] = w.a[0];
}

void SlidingMass::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  const auto x = ctx.state();
  const int mode = ctx.mode(0);
  Work& w = ctx.scratch(work_);
  w.r[0] = force(ctx, x[1]);
  w.qd[0] = x[1];
  friction_.accelerations(D_, w.r, w.qd, &mode, w.a, w.f, w.friction);
  friction_.zero_crossings(w.qd, &mode, w.f, g);
}

bool SlidingMass::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                               Eigen::Ref<Eigen::VectorXd> x) const {
  auto eval = [&](const Eigen::VectorXd& v, Eigen::MatrixXd& D, Eigen::VectorXd& r) {
    D = D_;
    r.resize(1);
    r[0] = force(ctx, v[0]);
  };
  return friction_.update(eval, crossed, modes, x.tail(1));
}

// x' = v, v' = (F - Fr(v)) / m while sliding (Fr's slope: Fv, plus the tanh law's); a
// stuck mass (mode 0) has x' = v' = 0 whatever F and v are, until the breakaway event.
void SlidingMass::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  const bool stuck = events_ && ctx.mode(0) == 0;
  auto A = J.values(JacobianPart::dxdot_dx());
  auto B = J.values(JacobianPart::dxdot_du(F_));
  if (stuck) {
    A.setZero();
    B.setZero();
  } else {
    double slope = friction_.Fv()[0];
    if (tanh_) {
      const double th = std::tanh(ctx.state()[1] / v_eps_);
      slope += tanh_fc_ * (1 - th * th) / v_eps_;
    }
    A[0] = 1.0;
    A[1] = -slope / m_;
    B[0] = 1.0 / m_;
  }
  J.values(JacobianPart::dy_dx(0)).setOnes();
  J.values(JacobianPart::dy_dx(1)).setOnes();
}

BlockType SlidingMass::type() {
  ParamList<Settings> p;
  p.add(&Settings::m, ParamSpec::number("m", 1.0, "mass [kg]").positive());
  p.add(&Settings::Fc, ParamSpec::number("Fc", 0.0, "Coulomb friction force [N]").nonnegative());
  p.add(&Settings::Fv, ParamSpec::number("Fv", 0.0, "viscous friction [N s/m]").nonnegative());
  p.add(&Settings::x0, ParamSpec::number("x0", 0.0, "initial position [m]"));
  p.add(&Settings::v0, ParamSpec::number("v0", 0.0, "initial velocity [m/s]"));
  p.add(&Settings::friction,
        ParamSpec::string("friction", "stick_slip", {"stick_slip", "tanh", "sign"}, "Coulomb law"));
  p.add(&Settings::v_eps, ParamSpec::number("v_eps", 1e-3, "velocity scale of the tanh law [m/s]").positive());
  return make_block_type<SlidingMass>("sliding_mass", "mass with Coulomb + viscous friction (stick-slip events)",
                                      std::move(p), BlockRole::plant);
}

}  // namespace blocksim::blocks
