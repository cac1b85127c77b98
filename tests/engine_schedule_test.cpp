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

TEST(EngineSchedule, DemuxPortsAreScheduledSeparately) {
  // y1 of the demux feeds back into a mux that forms its own input -- but only through
  // an integrator, and y2 is independent: no loop.
  EXPECT_NO_THROW(load_text(R"({"name": "ports", "blocks": [
      {"name": "m", "type": "mux", "params": {"sizes": [1, 1]}},
      {"name": "d", "type": "demux", "params": {"sizes": [1, 1]}},
      {"name": "x", "type": "integrator"},
      {"name": "c", "type": "constant"}],
    "connections": [{"from": "m.y", "to": "d.u"}, {"from": "d.y1", "to": "x.u"},
                    {"from": "x.y", "to": "m.u1"}, {"from": "c.y", "to": "m.u2"}]})"));
}

}  // namespace
}  // namespace blocksim::testing
