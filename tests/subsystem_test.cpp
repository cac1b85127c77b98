// Subsystems: flattening is exact, parameters can be overridden, errors name the path
// through the hierarchy, include cycles and loops that only flattening reveals are caught.
#include <fstream>

#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

LoadedDiagram load(const std::string& file) {
  return load_diagram(source_path("tests/subsystems/" + file), registry());
}

Diagnostics problems_of(const std::string& file) {
  try {
    load(file);
  } catch (const InputError& e) {
    return e.diagnostics();
  }
  ADD_FAILURE() << file << " loaded";
  return {};
}

TEST(Subsystems, NestedDiagramGivesBitIdenticalSignalsToTheFlatOne) {
  LoadedDiagram nested = load("nested.json"), flat = load("flat.json");
  const auto a = simulate(*nested.diagram, nested.spec.simulation);
  const auto b = simulate(*flat.diagram, flat.spec.simulation);
  ASSERT_TRUE(a.complete && b.complete);
  EXPECT_EQ(a.values, b.values);
  EXPECT_EQ(a.times, b.times);
  EXPECT_EQ(a.stats.steps, b.stats.steps);
  // Logged names carry the hierarchy.
  EXPECT_GE(a.column("ctrl/law/kp.y[0]"), 0);
  EXPECT_GE(a.column("ctrl/limit.y[0]"), 0);
  EXPECT_GE(b.column("kp.y[0]"), 0);
}

TEST(Subsystems, ParameterOverridesReachTheInnerBlocks) {
  nlohmann::json d = read_json("tests/subsystems/nested.json");
  nlohmann::json f = read_json("tests/subsystems/flat.json");
  for (auto& b : d["blocks"])
    if (b["name"] == "ctrl") {
      b["subsystem"] = source_path("tests/subsystems/controller.json");
      b["params"] = {{"kp", 10.0}, {"limit", 5.0}};
    }
  for (auto& b : f["blocks"]) {
    if (b["name"] == "kp") b["params"]["k"] = 10.0;
    if (b["name"] == "limit") b["params"]["upper"] = 5.0;
  }
  const auto a = run_json(d), b = run_json(f);
  ASSERT_TRUE(a.complete && b.complete);
  EXPECT_EQ(a.values, b.values);
  const auto base = simulate(*load("nested.json").diagram, load("nested.json").spec.simulation);
  EXPECT_NE(a.values, base.values) << "the overrides changed the run";
}

TEST(Subsystems, ErrorsNameThePathThroughTheHierarchy) {
  nlohmann::json d = read_json("tests/subsystems/nested.json");
  for (auto& b : d["blocks"])
    if (b["name"] == "ctrl") {
      b["subsystem"] = source_path("tests/subsystems/controller.json");
      b["params"] = {{"kp", "fast"}, {"gain", 1}};
    }
  Diagnostics p = problems(d.dump());
  // One path syntax: filed under the subsystem block, with the chain of files and the JSON
  // path inside the innermost one.
  EXPECT_TRUE(has_problem(p, "/blocks/3/subsystem",
                          "subsystem \"ctrl\" (" + source_path("tests/subsystems/controller.json") +
                              "): /blocks/0/subsystem: subsystem \"law\" (" + source_path("tests/subsystems/pd.json") +
                              "): /blocks/1/params/k: parameter k must be a number or an array of rows"))
      << dump(p);
  EXPECT_THAT(dump(p), ::testing::Not(::testing::HasSubstr("is not connected"))) << "no follow-on errors";
  EXPECT_TRUE(has_problem(p, "/blocks/3/params/gain",
                          "subsystem \"ctrl\" exposes no parameter \"gain\" (exposed: kp, limit; its sampling: "
                          "sample_time, method, substeps; any inner parameter is set as \"block.param\")"))
      << dump(p);
}

TEST(Subsystems, AnUnconnectedExposedInputIsReportedOnceByTheInstancesNameWhereItIsWritten) {
  nlohmann::json d = read_json("tests/subsystems/nested.json");
  for (auto& b : d["blocks"])
    if (b["name"] == "ctrl") b["subsystem"] = source_path("tests/subsystems/controller.json");
  nlohmann::json kept = nlohmann::json::array();
  for (auto& c : d["connections"])
    if (c["to"] != "ctrl.v") kept.push_back(c);
  d["connections"] = kept;
  Diagnostics p = problems(d.dump());
  EXPECT_TRUE(has_problem(
      p, "/blocks/3", "input ctrl.v of subsystem \"ctrl\" (1 element(s)) is not connected (it feeds ctrl/law/kd.u)"))
      << dump(p);
  EXPECT_EQ(p.size(), 1u) << dump(p);
  EXPECT_THAT(dump(p), ::testing::Not(::testing::HasSubstr("ctrl/law/kd.u (1 element(s)) is not connected")));
}

TEST(Subsystems, AConnectionToAnInputTheSubsystemDoesNotExposeListsTheExposedOnes) {
  nlohmann::json d = read_json("diagrams/fig5_nmpc_estimator49.json");
  for (auto& c : d["connections"]) {
    if (c["to"].is_string() && c["to"] == "controller.y") c["to"] = "controller.yy";
    if (c["to"].is_array())
      for (auto& t : c["to"])
        if (t == "controller.y") t = "controller.yy";
  }
  Diagnostics p = problems(d.dump());
  EXPECT_THAT(dump(p), ::testing::HasSubstr("subsystem \"controller\" exposes no input \"yy\" (did you mean \"y\"?) "
                                            "(exposed: estimator_q, estimator_qd, y, yr, yrd, yrdd)"));
}

// Any inner parameter is set from the instance as "block.param", exposed or not; it gives
// the same run as editing the subsystem file, and a wrong block name is named.
TEST(Subsystems, AnInstanceSetsAnyInnerParameterAsBlockDotParam) {
  nlohmann::json exposed = read_json("diagrams/fig5_nmpc_estimator49.json");
  nlohmann::json inner = exposed;
  for (auto& b : exposed["blocks"])
    if (b["name"] == "controller") b["params"] = {{"L", 50}};
  for (auto& b : inner["blocks"])
    if (b["name"] == "controller") b["params"] = {{"estimator.L", 50}, {"observer.h1", 1e4}};
  const auto a = run_json(exposed), b = run_json(inner);
  ASSERT_TRUE(a.complete && b.complete);
  EXPECT_EQ(a.values, b.values);
  const auto base = run_json(read_json("diagrams/fig5_nmpc_estimator49.json"));
  EXPECT_NE(a.values, base.values) << "L = 50 changes the run";
  for (auto& b : inner["blocks"])
    if (b["name"] == "controller") b["params"] = {{"estimatr.L", 50}, {"law.tau_rr", 1}};
  Diagnostics p = problems(inner.dump());
  EXPECT_THAT(dump(p),
              ::testing::HasSubstr("subsystem \"controller\" has no block \"estimatr\" (did you mean \"estimator\"?)"));
  EXPECT_THAT(dump(p), ::testing::HasSubstr("unknown parameter \"tau_rr\""));
}

// An exposed input with a "default" is fed from inside when the instance leaves it
// unconnected, and from outside when connected: both wirings one connection apart.
TEST(Subsystems, AnExposedInputWithADefaultIsFedFromInsideUnlessConnected) {
  const auto dir = std::filesystem::path(::testing::TempDir()) / "default_input";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "sub.json") << R"({"name": "sub", "interface": {
      "inputs": {"u": {"to": ["g.u"], "default": "c.y"}}, "outputs": {"y": "g.y"}},
    "blocks": [{"name": "c", "type": "constant", "params": {"value": 2}},
               {"name": "g", "type": "gain", "params": {"k": 3}}]})";
  auto top = [&](bool connect) {
    nlohmann::json d = {{"name", "top"},
                        {"blocks",
                         {{{"name", "s"}, {"subsystem", (dir / "sub.json").string()}},
                          {{"name", "five"}, {"type", "constant"}, {"params", {{"value", 5}}}},
                          {{"name", "i"}, {"type", "integrator"}}}},
                        {"connections", {{{"from", "s.y"}, {"to", "i.u"}}}},
                        {"simulation", {{"t_final", 1.0}}},
                        {"log", {"i.y"}}};
    if (connect) d["connections"].push_back({{"from", "five.y"}, {"to", "s.u"}});
    return d;
  };
  LoadOptions here;
  here.include_paths.push_back(dir);
  auto run = [&](const nlohmann::json& d) {
    LoadedDiagram l = load_diagram_text(d.dump(), registry(), (dir / "top.json").string(), here);
    return simulate(*l.diagram, l.spec.simulation);
  };
  const auto inside = run(top(false)), outside = run(top(true));
  ASSERT_TRUE(inside.complete && outside.complete) << inside.failure << outside.failure;
  EXPECT_NEAR(value_at(inside, "i.y[0]", 1.0), 6.0, 1e-6);    // integral of 3 * 2 over 1 s
  EXPECT_NEAR(value_at(outside, "i.y[0]", 1.0), 15.0, 1e-6);  // integral of 3 * 5
}

TEST(Subsystems, ASubsystemThatIncludesItselfIsAnErrorNotAHang) {
  Diagnostics p = problems_of("cycle_top.json");
  ASSERT_FALSE(p.empty());
  EXPECT_THAT(dump(p), ::testing::HasSubstr("includes itself"));
  EXPECT_THAT(dump(p), ::testing::HasSubstr("cycle_a.json"));
  EXPECT_THAT(dump(p), ::testing::HasSubstr("cycle_b.json"));
}

TEST(Subsystems, AnAlgebraicLoopThatOnlyFlatteningRevealsIsCaught) {
  Diagnostics p = problems_of("loop_after_flattening.json");
  EXPECT_TRUE(has_problem(p, "/connections", "algebraic loop")) << dump(p);
  EXPECT_THAT(dump(p), ::testing::HasSubstr("p/g.y"));
}

TEST(Subsystems, ThePaperControllerSubsystemReproducesTheFlatFigure5Loop) {
  // fig5_nmpc_estimator49 uses diagrams/subsystems/nmpc_observer_estimator49.json; built
  // flat from the same blocks it gives the same bits.
  nlohmann::json nested = read_json("diagrams/fig5_nmpc_estimator49.json");
  nlohmann::json flat = read_json("diagrams/fig5_nmpc_estimator49.json");
  const nlohmann::json sub = read_json("diagrams/subsystems/nmpc_observer_estimator49.json");
  nlohmann::json blocks = nlohmann::json::array();
  for (const auto& b : flat["blocks"]) {
    if (b["name"] != "controller") {
      blocks.push_back(b);
      continue;
    }
    for (auto ib : sub["blocks"]) {
      if (ib["name"] == "estimator") ib["params"]["L"] = 100;
      blocks.push_back(ib);
    }
  }
  flat["blocks"] = blocks;
  flat["connections"] = sub["connections"];
  for (const auto& c : std::vector<std::pair<std::string, std::string>>{{"saturation.y", "plant.u"},
                                                                        {"disturbance.y", "plant.b"},
                                                                        {"plant.y", "observer.y"},
                                                                        {"ref.yr", "law.yr"},
                                                                        {"ref.yr", "estimator.yr"},
                                                                        {"ref.yrd", "law.yrd"},
                                                                        {"ref.yrd", "estimator.yrd"},
                                                                        {"ref.yrdd", "law.yrdd"},
                                                                        {"plant.y", "tracking_error.u1"},
                                                                        {"ref.yr", "tracking_error.u2"},
                                                                        {"plant.x", "observer_error.u1"},
                                                                        {"observer.xh", "observer_error.u2"},
                                                                        {"observer.xh1", "estimator.q"},
                                                                        {"observer.xh2", "estimator.qd"}})
    flat["connections"].push_back({{"from", c.first}, {"to", c.second}});
  flat.erase("log");
  flat.erase("plots");
  nested.erase("log");
  nested.erase("plots");
  nested["simulation"]["output_interval"] = flat["simulation"]["output_interval"] = 1e-3;
  const auto a = run_json(nested), b = run_json(flat);
  ASSERT_TRUE(a.complete && b.complete) << a.failure << b.failure;
  EXPECT_EQ(a.values, b.values);

  // The other wiring is one connection per input away: the estimator fed by the measured
  // states (estimator_q, estimator_qd connected) against the flat loop rewired the same way.
  nested["connections"].push_back({{"from", "plant.y"}, {"to", "controller.estimator_q"}});
  nested["connections"].push_back({{"from", "plant.qd"}, {"to", "controller.estimator_qd"}});
  rewire(flat, "estimator.q", "plant.y");
  rewire(flat, "estimator.qd", "plant.qd");
  const auto c = run_json(nested), e = run_json(flat);
  ASSERT_TRUE(c.complete && e.complete) << c.failure << e.failure;
  EXPECT_EQ(c.values, e.values);
  EXPECT_NE(c.values, a.values) << "the measured states are not the observer's estimates";
}

}  // namespace
}  // namespace blocksim::testing
