// Every validation error of the loader, from small bad diagrams: message and JSON path.
#include <fstream>
#include <set>

#include "blocks/standard_blocks.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "tests/cli_support.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

// A valid two-block diagram that the cases below break in one place each.
std::string diagram(const std::string& blocks, const std::string& connections, const std::string& extra = "") {
  return R"({"name": "t", "blocks": [)" + blocks + R"(], "connections": [)" + connections + "]" + extra + "}";
}
const std::string kSrc = R"({"name": "src", "type": "constant", "params": {"value": [1, 2]}})";
const std::string kInt = R"({"name": "int", "type": "integrator", "params": {"size": 2}})";
const std::string kWire = R"({"from": "src.y", "to": "int.u"})";

TEST(DiagramValidation, ValidDiagramLoads) {
  LoadedDiagram d = load_text(diagram(kSrc + "," + kInt, kWire));
  EXPECT_EQ(d.diagram->num_blocks(), 2);
  EXPECT_EQ(d.diagram->size(), 2);
}

TEST(DiagramValidation, SyntaxErrorGivesLineAndColumn) {
  Diagnostics d = problems("{\n  \"name\": \"t\",\n  \"blocks\": [,]\n}");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d.items()[0].line, 3);
  EXPECT_EQ(d.items()[0].column, 14);
  EXPECT_THAT(d.items()[0].message, ::testing::HasSubstr("not valid JSON"));
}

TEST(DiagramValidation, UnknownBlockType) {
  Diagnostics d = problems(diagram(R"({"name": "a", "type": "warp_drive"})", ""));
  EXPECT_TRUE(has_problem(d, "/blocks/0/type", "unknown block type \"warp_drive\"")) << dump(d);
}

TEST(DiagramValidation, UnknownParameter) {
  Diagnostics d = problems(diagram(R"({"name": "a", "type": "constant", "params": {"valeu": 1}})", ""));
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/valeu", "unknown parameter \"valeu\"")) << dump(d);
}

TEST(DiagramValidation, WrongParameterType) {
  Diagnostics d = problems(diagram(R"({"name": "a", "type": "step", "params": {"time": "soon"}})", ""));
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/time", "must be a number")) << dump(d);
}

TEST(DiagramValidation, ParameterOutOfRange) {
  Diagnostics d = problems(diagram(R"({"name": "a", "type": "integrator", "params": {"size": 0}})", ""));
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/size", "must be in [1, 1000000], got 0")) << dump(d);
}

TEST(DiagramValidation, MatrixOfWrongShapeNamesBothShapes) {
  Diagnostics d = problems(diagram(
      R"({"name": "ss", "type": "state_space", "params": {"A": [[0, 1], [0, 0]], "B": [[1]], "C": [[1, 0]]}})", ""));
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/B", "B must have 2 rows")) << dump(d);
}

TEST(DiagramValidation, UnknownPortListsTheBlocksPorts) {
  Diagnostics d = problems(diagram(kSrc + "," + kInt, R"({"from": "src.out", "to": "int.u"})"));
  EXPECT_TRUE(has_problem(d, "/connections/0/from", "has no output port \"out\" (outputs: y)")) << dump(d);
}

TEST(DiagramValidation, UnknownBlockInConnection) {
  Diagnostics d = problems(diagram(kSrc + "," + kInt, R"({"from": "nothere.y", "to": "int.u"})"));
  EXPECT_TRUE(has_problem(d, "/connections/0/from", "no block named \"nothere\"")) << dump(d);
}

TEST(DiagramValidation, SizeMismatchGivesBothSizes) {
  const std::string int3 = R"({"name": "int", "type": "integrator", "params": {"size": 3}})";
  Diagnostics d = problems(diagram(kSrc + "," + int3, kWire));
  EXPECT_TRUE(has_problem(d, "/connections/0/to", "src.y has 2 element(s), int.u expects 3")) << dump(d);
}

TEST(DiagramValidation, ASizeMismatchIsReportedOnceAtTheConnectionNotAgainAsUnconnected) {
  const std::string int3 = R"({"name": "int", "type": "integrator", "params": {"size": 3}})";
  Diagnostics d = problems(diagram(kSrc + "," + int3, kWire));
  EXPECT_EQ(d.size(), 1u) << dump(d);
  EXPECT_THAT(dump(d), ::testing::Not(::testing::HasSubstr("not connected")));
}

TEST(DiagramValidation, AMisspelledTopLevelKeyIsTheOnlyProblemReported) {
  // "simulaton" once added four false errors about the log entries of subsystem blocks:
  // the subsystems were not flattened after a parse error.
  nlohmann::json d = read_json("diagrams/fig5_nmpc_estimator49.json");
  d["simulaton"] = d["simulation"];
  d.erase("simulation");
  Diagnostics p = problems(d.dump());
  ASSERT_EQ(p.size(), 1u) << dump(p);
  EXPECT_TRUE(has_problem(p, "/simulaton", "unknown top-level key \"simulaton\" (did you mean \"simulation\"?)"))
      << dump(p);
}

TEST(DiagramValidation, AVectorOfTheWrongLengthSaysWhatSetsTheLength) {
  Diagnostics d =
      problems(diagram(R"({"name": "s", "type": "sine", "params": {"amplitude": [1, 2, 3], "omega": [1, 2]}})", ""));
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/omega",
                          "omega must have 1 or 3 elements (as many as amplitude, which has 3), got 2"))
      << dump(d);
}

TEST(DiagramValidation, UnconnectedInput) {
  Diagnostics d = problems(diagram(kSrc + "," + kInt, ""));
  EXPECT_TRUE(has_problem(d, "/blocks/1", "input int.u (2 element(s)) is not connected")) << dump(d);
}

TEST(DiagramValidation, UnconnectedOutputIsFine) {
  const std::string extra = R"({"name": "spare", "type": "constant"})";
  const LoadedDiagram d = load_text(diagram(kSrc + "," + kInt + "," + extra, kWire));
  ASSERT_EQ(d.diagram->num_blocks(), 3);
  EXPECT_GE(d.diagram->find_block("spare"), 0);  // kept and evaluated, its output read by nothing
  const SimulationResult r = simulate(*d.diagram, d.spec.simulation);
  EXPECT_TRUE(r.complete) << r.failure;
}

TEST(DiagramValidation, InputDrivenTwice) {
  const std::string src2 = R"({"name": "src2", "type": "constant", "params": {"value": [3, 4]}})";
  Diagnostics d = problems(diagram(kSrc + "," + src2 + "," + kInt, kWire + R"(, {"from": "src2.y", "to": "int.u"})"));
  EXPECT_TRUE(has_problem(d, "/connections/1/to", "input int.u is driven twice: by src.y")) << dump(d);
}

TEST(DiagramValidation, DuplicateInstanceNames) {
  Diagnostics d = problems(diagram(kSrc + "," + kSrc, ""));
  EXPECT_TRUE(has_problem(d, "/blocks/1/name", "duplicate block name \"src\" (first used at /blocks/0)")) << dump(d);
}

TEST(DiagramValidation, AlgebraicLoopNamesTheCycleInOrder) {
  // a = gain(b), b = gain(c), c = sum(a, src): a -> b? wired so the cycle is g1 -> g2 -> s -> g1.
  const std::string blocks =
      R"({"name": "g1", "type": "gain", "params": {"k": 2}},
         {"name": "g2", "type": "gain", "params": {"k": 3}},
         {"name": "s", "type": "sum", "params": {"signs": "++"}},
         {"name": "c", "type": "constant"})";
  const std::string wires =
      R"({"from": "g1.y", "to": "g2.u"}, {"from": "g2.y", "to": "s.u1"},
         {"from": "c.y", "to": "s.u2"}, {"from": "s.y", "to": "g1.u"})";
  Diagnostics d = problems(diagram(blocks, wires));
  ASSERT_TRUE(has_problem(d, "/connections", "algebraic loop")) << dump(d);
  // The cycle is printed in data-flow order, starting anywhere on it.
  const std::string& m = d.items().back().message;
  const bool in_order = m.find("g1.y -> g2.y -> s.y -> g1.y") != std::string::npos ||
                        m.find("g2.y -> s.y -> g1.y -> g2.y") != std::string::npos ||
                        m.find("s.y -> g1.y -> g2.y -> s.y") != std::string::npos;
  EXPECT_TRUE(in_order) << m;
}

TEST(DiagramValidation, ReportsEveryProblemNotJustTheFirst) {
  const std::string blocks =
      R"({"name": "a", "type": "nope"},
         {"name": "b", "type": "step", "params": {"time": "x"}},
         {"name": "c", "type": "integrator"})";
  Diagnostics d = problems(diagram(blocks, R"({"from": "zz.y", "to": "c.u"})", R"(, "simulation": {"rtol": -1})"));
  EXPECT_TRUE(has_problem(d, "/blocks/0/type", "unknown block type")) << dump(d);
  EXPECT_TRUE(has_problem(d, "/blocks/1/params/time", "must be a number")) << dump(d);
  EXPECT_TRUE(has_problem(d, "/connections/0/from", "no block named \"zz\"")) << dump(d);
  EXPECT_TRUE(has_problem(d, "/simulation/rtol", "rtol must be > 0")) << dump(d);
}

TEST(DiagramValidation, BadSimulationSettings) {
  Diagnostics d = problems(
      diagram(kSrc + "," + kInt, kWire,
              R"(, "simulation": {"t_start": 1, "t_final": 1, "solver": "magic", "dt": 0, "output_interval": -1})"));
  EXPECT_TRUE(has_problem(d, "/simulation/t_final", "t_final must be > t_start")) << dump(d);
  EXPECT_TRUE(has_problem(d, "/simulation/solver", "unknown solver \"magic\"")) << dump(d);
  EXPECT_TRUE(has_problem(d, "/simulation/dt", "dt must be > 0")) << dump(d);
  EXPECT_TRUE(has_problem(d, "/simulation/output_interval", "must be >= 0")) << dump(d);
}

TEST(DiagramValidation, MissingRequiredTopLevelKeys) {
  Diagnostics d = problems(R"({"description": "no name, no blocks"})");
  EXPECT_TRUE(has_problem(d, "", "missing required key \"name\"")) << dump(d);
  EXPECT_TRUE(has_problem(d, "", "missing required key \"blocks\"")) << dump(d);
}

TEST(DiagramValidation, WrongTopLevelType) {
  Diagnostics d = problems("[1, 2, 3]");
  EXPECT_TRUE(has_problem(d, "", "must be a JSON object, got array")) << dump(d);
}

TEST(DiagramValidation, DeepNestingIsRefusedNotRecursed) {
  Diagnostics d = problems(std::string(100000, '[') + std::string(100000, ']'));
  ASSERT_EQ(d.size(), 1u);
  EXPECT_THAT(d.items()[0].message, ::testing::HasSubstr("nesting deeper than"));
}

TEST(DiagramValidation, AbsurdSizeIsRefusedNotAllocated) {
  Diagnostics d = problems(diagram(R"({"name": "i", "type": "integrator", "params": {"size": 1000000000}})", ""));
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/size", "must be in [1, 1000000]")) << dump(d);
}

TEST(DiagramValidation, OverflowingNumberIsRefusedWithItsPosition) {
  Diagnostics d = problems(diagram(R"({"name": "a", "type": "step", "params": {"time": 1e999}})", ""));
  ASSERT_EQ(d.size(), 1u) << dump(d);
  EXPECT_THAT(d.items()[0].message, ::testing::HasSubstr("number overflow"));
  EXPECT_EQ(d.items()[0].line, 1);
  EXPECT_GT(d.items()[0].column, 40);
}

TEST(DiagramValidation, NumbersGivenAsStringsAreRefused) {
  Diagnostics d =
      problems(diagram(R"({"name": "a", "type": "step", "params": {"time": "NaN", "after": ["Infinity"]}})", ""));
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/time", "must be a number, got \"NaN\"")) << dump(d);
  EXPECT_TRUE(has_problem(d, "/blocks/0/params/after/0", "must be a number")) << dump(d);
}

TEST(DiagramValidation, MissingFileAndDirectory) {
  expect_input_error([] { load_diagram("/nonexistent/diagram.json", registry()); },
                     {"/nonexistent/diagram.json", "no such file"});
  try {
    load_diagram(BLOCKSIM_SOURCE_DIR, registry());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("is a directory"));
  }
}

}  // namespace
}  // namespace blocksim::testing

namespace blocksim::testing {
namespace {

TEST(JsonPaths, KeysAreEscapedAsRfc6901SaysAndNestedPiecesNameTheirFiles) {
  EXPECT_EQ((JsonPath() / "blocks" / 3 / "params" / "a/b~c").str(), "/blocks/3/params/a~1b~0c");
  EXPECT_EQ((JsonPath() / "connections" / 2 / "to" / 1).before("to").str(), "/connections/2");
  // A key with '/' in a diagram is one member, not two levels: the pointer says so.
  Diagnostics p = problems(R"({"name": "d", "blocks": [{"name": "g", "type": "gain", "params": {"k/x": 1}}]})");
  EXPECT_TRUE(has_problem(p, "/blocks/0/params/k~1x", "unknown parameter \"k/x\"")) << dump(p);
  // Two levels of subsystems: the message is filed under the top-level block and walks the files.
  Origin inner(JsonPath() / "blocks" / 1 / "params" / "k");
  const Origin mid = inner.through("law", "pd.json", JsonPath() / "blocks" / 0);
  const Origin top = mid.through("ctrl", "c.json", JsonPath() / "blocks" / 3);
  Diagnostics d;
  report(d, top, "bad");
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d.items()[0].path, "/blocks/3/subsystem");
  EXPECT_EQ(d.items()[0].message,
            "subsystem \"ctrl\" (c.json): /blocks/0/subsystem: subsystem \"law\" (pd.json): /blocks/1/params/k: bad");
}

TEST(Plots, EveryCommandChecksThePlotsSectionWhenItReadsTheDiagram) {
  // A bad plots section is refused by check, run, compare and stiffness alike (it used to
  // be checked by some commands only).
  const std::string dir = ::testing::TempDir();
  const std::string file = dir + "/bad_plot.json";
  std::ofstream(file) << R"({"name": "d", "blocks": [{"name": "c", "type": "constant"}],
      "simulation": {"t_final": 0.1},
      "plots": [{"file": "x.png", "panels": [{"series": [{"signal": "c.y[0]", "colour": "red"}]}]}]})";
  for (const char* cmd : {"check", "run", "compare", "stiffness"}) {
    std::vector<std::string> args = {cmd, file};
    if (std::string(cmd) == "run") args.insert(args.end(), {"--out", dir + "/bad_plot_out", "-q"});
    if (std::string(cmd) == "compare") args.insert(args.end(), {"--solvers", "bdf", "--out", dir + "/bad_plot_cmp"});
    const auto r = cli(args);
    EXPECT_EQ(r.rc, 2) << cmd << ": " << r.err;
    EXPECT_NE(r.err.find("/plots/0/panels/0/series/0/colour: unknown series key \"colour\""), std::string::npos)
        << cmd << ": " << r.err;
  }
}

TEST(Plots, AnIndexPastALoggedPortSaysSoAndGivesTheSize) {
  const std::string file = ::testing::TempDir() + "/plot_index.json";
  std::ofstream(file) << R"({"name": "d", "blocks": [{"name": "c", "type": "constant", "params": {"value": [1, 2]}}],
      "plots": [{"file": "x.png", "panels": [{"series": [{"signal": "c.y[5]"}, {"signal": "q.y[0]"}]}]}]})";
  const auto r = cli({"check", file});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("/plots/0/panels/0/series/0/signal: signal \"c.y[5]\": c.y is logged but has 2 element(s), "
                       "c.y[0] to c.y[1]"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("/plots/0/panels/0/series/1/signal: signal \"q.y[0]\" is not a logged column"),
            std::string::npos)
      << r.err;
}

TEST(Signals, ListsEveryOutputPortWithItsSizeAndWhetherItIsLogged) {
  const std::string file = source_path("diagrams/fig5_nmpc_estimator49.json");
  const auto r = cli({"signals", file, "--json"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto list = nlohmann::json::parse(r.out);
  BlockRegistry reg;
  register_standard_blocks(reg);
  const LoadedDiagram d = load_diagram(file, reg);
  std::size_t ports = 0;
  for (int b = 0; b < d.diagram->num_blocks(); ++b)
    ports += static_cast<std::size_t>(d.diagram->block(b).num_outputs());
  ASSERT_EQ(list.size(), ports);
  std::set<std::string> logged_in_diagram, logged_listed;
  for (const auto& l : d.spec.log) logged_in_diagram.insert(l.signal);
  for (const auto& e : list) {
    if (e["logged"].get<bool>()) logged_listed.insert(e["signal"].get<std::string>());
    if (e["signal"] == "plant.y") {
      EXPECT_EQ(e["size"], 2);
    }
  }
  EXPECT_EQ(logged_listed, logged_in_diagram);
  EXPECT_NE(cli({"signals", file}).out.find("controller/estimator.eta_hat"), std::string::npos);
}

// `blocks` shows every type's ports: built from the defaults and, for the parameters
// without one, their examples. Only from_file needs more (a file) and says so.
TEST(BlockTypes, EveryBuiltInTypeShowsItsPorts) {
  auto r = cli({"blocks", "--json"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto all = nlohmann::json::parse(r.out);
  ASSERT_GT(all.size(), 40u);
  for (const auto& t : all) {
    const std::string name = t["type"];
    if (name == "from_file") {
      EXPECT_THAT(t.value("note", ""), ::testing::HasSubstr("missing required parameter \"data\""));
      continue;
    }
    EXPECT_FALSE(t.contains("note")) << name << ": " << t.value("note", "");
    EXPECT_FALSE(t["states"].is_null()) << name;
    EXPECT_FALSE(t["outputs"].empty() && t["inputs"].empty()) << name;
    for (const auto& p : t["params"]) {
      if (p["required"].get<bool>()) {
        EXPECT_TRUE(t["ports_for"].contains(p["name"])) << name << "." << p["name"];
      }
    }
  }
  r = cli({"blocks", "transport_delay"});
  EXPECT_THAT(r.out, ::testing::HasSubstr("ports and states for {\"delay\":0.1}:"));
  EXPECT_THAT(r.out, ::testing::HasSubstr("delay        number in (0, 1000000000], required, e.g. 0.1:"));
}

// A subsystem file is checked as a subsystem: its exposed inputs are fed by its user, so
// they are no errors; what its interface names must exist; `blocks FILE` describes it.
TEST(Subsystems, CheckAndBlocksTreatAFileWithAnInterfaceAsASubsystem) {
  const std::string file = source_path("diagrams/subsystems/nmpc_observer_estimator49.json");
  auto r = cli({"check", file});
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr("ok as a subsystem (4 blocks"));
  EXPECT_THAT(r.out, ::testing::HasSubstr("inputs estimator_q[2], estimator_qd[2], y[2], yr[2], yrd[2], yrdd[2]; "
                                          "outputs eta_hat[2], u[2], u_law[2], xh[4]"));
  r = cli({"blocks", file});
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr("yr           size 2 (feeds law.yr, estimator.yr)"));
  EXPECT_THAT(r.out, ::testing::HasSubstr("xh           size 4 (from observer.xh)"));
  EXPECT_THAT(r.out,
              ::testing::HasSubstr("estimator_q  size 2 (feeds estimator.q; from observer.xh1 when unconnected)"));
  EXPECT_THAT(r.out,
              ::testing::HasSubstr(
                  "L            vector > 0, default 100: gain L = l I (number or per joint) (sets estimator.L)"));
  r = cli({"blocks", file, "--json"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j[0]["states"], 4 + 2) << "the observer's x_hat and the estimator's integral";

  // An interface naming a port that is not there is an error of the file.
  nlohmann::json bad = nlohmann::json::parse(slurp(file));
  bad["interface"]["inputs"]["y"] = "observer.yy";
  bad["interface"]["outputs"]["u"] = "saturation.out";
  const auto tmp = temp_dir("bad_interface") / "sub.json";
  std::filesystem::create_directories(tmp.parent_path());
  std::ofstream(tmp) << bad.dump();
  r = cli({"check", tmp.string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr(
                         "/interface/inputs/y: block \"observer\" (high_gain_observer) has no input port \"yy\""));
  EXPECT_THAT(r.err, ::testing::HasSubstr(
                         "/interface/outputs/u: block \"saturation\" (saturation) has no output port \"out\""));
}

}  // namespace
}  // namespace blocksim::testing
