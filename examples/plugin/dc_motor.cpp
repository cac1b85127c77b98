// dc_motor: armature-controlled DC motors between a control law and an arm, one per joint.
//   inputs:  v  (n) armature voltage [V]; qd (n) joint velocity [rad/s] (back EMF)
//   outputs: tau (n) joint torque [N m], no direct feedthrough
//   states:  i (n) armature current [A], zero initially
//
//   L di/dt = v - R i - Ke qd,    tau = Kt i
//
// Written against blocksim's public block API only (framework/core/block.hpp, params.hpp,
// param_list.hpp, registry.hpp, plugin.hpp): what an out-of-tree plugin sees.
#include <framework/core/plugin.hpp>

namespace {

using blocksim::Block;
using blocksim::BlockType;
using blocksim::Context;
using blocksim::Feedthrough;
using blocksim::ParamSpec;

class DcMotor final : public blocksim::LeafBlock<DcMotor> {
 public:
  // What the parameters fill: each is declared once, in type(), bound to its member.
  struct Settings {
    int n;
    double R, L, Kt, Ke;
  };
  explicit DcMotor(const Settings& s) : R_(s.R), L_(s.L), Kt_(s.Kt), Ke_(s.Ke) {
    v_ = declare_input("v", s.n, "n: armature voltage");
    qd_ = declare_input("qd", s.n, "n: joint velocity");
    // tau = Kt i reads the state only: no feedthrough.
    declare_output("tau", s.n, &DcMotor::calc_tau, Feedthrough::none(), "n");
    declare_state(Eigen::VectorXd::Zero(s.n));
  }
  void calc_tau(const Context& ctx, Eigen::Ref<Eigen::VectorXd> tau) const { tau = Kt_ * ctx.state(); }
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> di) const override {
    di = (ctx.input(v_) - R_ * ctx.state() - Ke_ * ctx.input(qd_)) / L_;
  }
  static BlockType type() {
    blocksim::ParamList<Settings> p;
    p.add(&Settings::n, ParamSpec::integer("n", 2, "number of joints").at_least(1).at_most(64));
    p.add(&Settings::R, ParamSpec::number("R", 1.0, "armature resistance [ohm]").positive());
    p.add(&Settings::L, ParamSpec::number("L", 1e-3, "armature inductance [H]").positive());
    p.add(&Settings::Kt, ParamSpec::number("Kt", 0.5, "torque constant [N m/A]").positive());
    p.add(&Settings::Ke, ParamSpec::number("Ke", 0.5, "back-EMF constant [V s/rad]").nonnegative());
    return blocksim::make_block_type<DcMotor>(
        "dc_motor", "armature-controlled DC motor per joint: L i' = v - R i - Ke qd, tau = Kt i", std::move(p),
        blocksim::BlockRole::plant);  // drawings colour it as a plant
  }

 private:
  double R_, L_, Kt_, Ke_;
  int v_, qd_;
};

void register_blocks(blocksim::BlockRegistry& r) { r.add(DcMotor::type()); }

}  // namespace

BLOCKSIM_PLUGIN("dc_motor", register_blocks)
