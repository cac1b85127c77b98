#include "blocks/sliding_mass.hpp"

#include <cmath>

namespace blocksim::blocks {

SlidingMass::SlidingMass(const Params& p)
    : m_(p.number("m")),
      v_eps_(p.number("v_eps")),
      tanh_(p.string("friction") == "tanh"),
      events_(p.string("friction") == "stick_slip" && p.number("Fc") > 0),
      friction_(Eigen::VectorXd::Constant(1, tanh_ ? 0.0 : p.number("Fc")), Eigen::VectorXd::Constant(1, p.number("Fv"))),
      D_(Eigen::MatrixXd::Constant(1, 1, p.number("m"))) {
  work_ = declare_scratch([] { return Work(); });
  F_ = declare_input("F", 1);
  declare_output("x", 1, &SlidingMass::calc_x, Feedthrough::none(), "position [m]");
  declare_output("v", 1, &SlidingMass::calc_v, Feedthrough::none(), "velocity [m/s]");
  declare_state(Eigen::Vector2d(p.number("x0"), p.number("v0")));
  if (events_) {
    declare_modes(friction_.initial_modes(Eigen::VectorXd::Constant(1, p.number("v0"))));
    declare_zero_crossings(friction_.zero_crossing_names("mass"));
  }
  tanh_fc_ = p.number("Fc");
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

BlockType SlidingMass::type() {
  return make_block_type<SlidingMass>(
      "sliding_mass", "mass with Coulomb + viscous friction (stick-slip events)",
      {ParamSpec::number("m", 1.0, "mass [kg]").positive(),
       ParamSpec::number("Fc", 0.0, "Coulomb friction force [N]").nonnegative(),
       ParamSpec::number("Fv", 0.0, "viscous friction [N s/m]").nonnegative(),
       ParamSpec::number("x0", 0.0, "initial position [m]"),
       ParamSpec::number("v0", 0.0, "initial velocity [m/s]"),
       ParamSpec::string("friction", "stick_slip", {"stick_slip", "tanh", "sign"}, "Coulomb law"),
       ParamSpec::number("v_eps", 1e-3, "velocity scale of the tanh law [m/s]").positive()},
      BlockRole::plant);
}

}  // namespace blocksim::blocks
