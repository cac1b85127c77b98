// Scheduling: evaluation follows data flow, not file order; loops through a state are fine.
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

TEST(EngineSchedule, ChainWrittenBackwardsEvaluatesInDataFlowOrder) {
  // y = 3 * (2 * (c + 1)) with the blocks listed last-first. A file-order evaluation would
  // read stale zeros at t = 0.
  auto r = run_text(R"({"name": "chain", "blocks": [
      {"name": "g3", "type": "gain", "params": {"k": 3}},
      {"name": "g2", "type": "gain", "params": {"k": 2}},
      {"name": "s", "type": "sum", "params": {"signs": "++"}},
      {"name": "one", "type": "constant", "params": {"value": 1}},
      {"name": "c", "type": "constant", "params": {"value": 4}}],
    "connections": [{"from": "g2.y", "to": "g3.u"}, {"from": "s.y", "to": "g2.u"},
                    {"from": "c.y", "to": "s.u1"}, {"from": "one.y", "to": "s.u2"}],
    "simulation": {"t_final": 1, "output_interval": 0.5}, "log": ["g3.y"]})");
  ASSERT_TRUE(r.complete) << r.failure;
  for (std::size_t i = 0; i < r.rows(); ++i) EXPECT_DOUBLE_EQ(r.at(i, 0), 30.0);
}

TEST(EngineSchedule, LoopThroughAnIntegratorIsAccepted) {
  // x' = -2 x: the loop int -> gain -> int is broken by the integrator's state.
  auto r = run_text(R"({"name": "decay", "blocks": [
      {"name": "k", "type": "gain", "params": {"k": -2}},
      {"name": "x", "type": "integrator", "params": {"x0": 1}}],
    "connections": [{"from": "x.y", "to": "k.u"}, {"from": "k.y", "to": "x.u"}],
    "simulation": {"t_final": 1, "rtol": 1e-10, "atol": 1e-12}, "log": ["x.y"]})");
  ASSERT_TRUE(r.complete) << r.failure;
  EXPECT_NEAR(r.at(r.rows() - 1, 0), std::exp(-2.0), 1e-8);
}

TEST(EngineSchedule, StateSpaceWithFeedthroughInALoopIsRejected) {
  // D != 0 makes y depend on u directly, so a loop through it is algebraic.
  Diagnostics d = problems(R"({"name": "loop", "blocks": [
      {"name": "ss", "type": "state_space", "params": {"A": [[-1]], "B": [[1]], "C": [[1]], "D": [[0.5]]}},
      {"name": "k", "type": "gain", "params": {"k": -1}}],
    "connections": [{"from": "ss.y", "to": "k.u"}, {"from": "k.y", "to": "ss.u"}]})");
  EXPECT_TRUE(has_problem(d, "/connections", "algebraic loop")) << dump(d);
}

TEST(EngineSchedule, StateSpaceWithoutFeedthroughInALoopIsAccepted) {
  EXPECT_NO_THROW(load_text(R"({"name": "loop", "blocks": [
      {"name": "ss", "type": "state_space", "params": {"A": [[-1]], "B": [[1]], "C": [[1]]}},
      {"name": "k", "type": "gain", "params": {"k": -1}}],
    "connections": [{"from": "ss.y", "to": "k.u"}, {"from": "k.y", "to": "ss.u"}]})"));
}

// A block with two outputs: `direct` reads input u at the same instant, `held` is its state
// only (x' = u - x). Only a scheduler that works per output port can run a loop that goes
// through `held` and back into u; a per-block one sees a loop.
class SplitFeedthrough final : public Block {
 public:
  explicit SplitFeedthrough(const Params&) {
    u_ = declare_input("u", 1);
    direct_ = declare_output("direct", 1, Feedthrough::of({u_}));
    held_ = declare_output("held", 1, Feedthrough::none());
    declare_state(Eigen::VectorXd::Constant(1, 1.0));
  }
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override {
    y = port == direct_ ? Eigen::VectorXd(ctx.input(u_)) : Eigen::VectorXd(ctx.state());
  }
  void calc_derivatives(const Context& ctx, Eigen::Ref<Eigen::VectorXd> xdot) const override {
    xdot = ctx.input(u_) - ctx.state();
  }
  static BlockType type() { return make_block_type<SplitFeedthrough>("split", "test block", {}); }

 private:
  int u_, direct_, held_;
};

// Declares its output without saying what it reads: the default (every input) applies.
class Undeclared final : public Block {
 public:
  explicit Undeclared(const Params&) {
    declare_output("y", 1, "no feedthrough declaration");
    u_ = declare_input("u", 1);  // declared after the output: still read by it
  }
  void calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override { y = ctx.input(u_); }
  static BlockType type() { return make_block_type<Undeclared>("undeclared", "test block", {}); }

 private:
  int u_;
};

BlockRegistry registry_with_test_blocks() {
  BlockRegistry r = registry();
  r.add(SplitFeedthrough::type());
  r.add(Undeclared::type());
  return r;
}

TEST(EngineSchedule, OutputPortsAreScheduledSeparatelyNotPerBlock) {
  // held -> gain(-3) -> u: no loop at the port level (held has no feedthrough). The
  // direct output must be evaluated after the gain: direct = -3 held at every row.
  const BlockRegistry reg = registry_with_test_blocks();
  LoadedDiagram d = load_diagram_text(R"({"name": "split", "blocks": [
      {"name": "s", "type": "split"}, {"name": "k", "type": "gain", "params": {"k": -3}}],
    "connections": [{"from": "s.held", "to": "k.u"}, {"from": "k.y", "to": "s.u"}],
    "simulation": {"t_final": 1, "output_interval": 0.1}, "log": ["s.direct", "s.held"]})",
                                      reg, "split.json");
  const SimulationResult r = simulate(*d.diagram, d.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  ASSERT_GT(r.rows(), 5u);
  for (std::size_t i = 0; i < r.rows(); ++i) EXPECT_DOUBLE_EQ(r.at(i, 0), -3.0 * r.at(i, 1)) << "row " << i;
  EXPECT_NEAR(value_at(r, "s.held[0]", 1.0), std::exp(-4.0), 1e-5);  // x' = -3x - x
}

TEST(EngineSchedule, AnOutputWithoutAFeedthroughDeclarationInALoopIsAnAlgebraicLoop) {
  const BlockRegistry reg = registry_with_test_blocks();
  try {
    load_diagram_text(R"({"name": "loop", "blocks": [
        {"name": "a", "type": "undeclared"}, {"name": "k", "type": "gain", "params": {"k": 0.5}}],
      "connections": [{"from": "a.y", "to": "k.u"}, {"from": "k.y", "to": "a.u"}]})",
                      reg, "loop.json");
    ADD_FAILURE() << "loaded";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("algebraic loop"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("a.y"));
  }
}

// A sampled subsystem's hit chooses the modes and evaluates every output in one pass
// (RunContext::update_modes_and_outputs): the same modes and signals as update_modes then
// eval_outputs, at states where the saturations and the friction switch.
TEST(EngineSchedule, ModesAndOutputsInOnePassAreModesThenOutputs) {
  LoadedDiagram d = load_diagram(source_path("diagrams/fig5_nmpc_estimator49.json"), registry());
  const CompiledDiagram& cd = *d.diagram;
  RunContext a(cd), b(cd);
  Eigen::VectorXd x0(cd.size());
  cd.initial_state(x0);
  std::srand(7);
  int switched = 0;
  for (int i = 0; i < 200; ++i) {
    const double scale = i % 2 ? 1e-3 : 50.0;  // near rest (friction sticks) and far (saturations)
    Eigen::VectorXd xa = x0 + scale * Eigen::VectorXd::Random(cd.size()), xb = xa;
    const double t = 0.025 * i;
    a.update_modes(t, xa, nullptr);
    ASSERT_TRUE(a.eval_outputs(t, xa.data())) << a.last_fault();
    ASSERT_TRUE(b.update_modes_and_outputs(t, xb)) << b.last_fault();
    ASSERT_EQ(a.modes(), b.modes()) << i;
    ASSERT_EQ(xa, xb) << i;
    for (int k = 0; k < cd.signal_size(); ++k) ASSERT_EQ(a.signal_buffer()[k], b.signal_buffer()[k]) << i << " " << k;
    RunContext fresh(cd);
    switched += fresh.modes() != b.modes();
    Eigen::VectorXd da(cd.size()), db(cd.size());
    ASSERT_EQ(a.rhs(t, xa.data(), da.data()), 0);
    ASSERT_EQ(b.derivatives_from_signals(t, db.data()), 0);
    ASSERT_EQ(da, db) << i;
  }
  EXPECT_GT(switched, 20);
}

}  // namespace
}  // namespace blocksim::testing
