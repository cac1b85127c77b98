// --set NAME=VALUE: a value replaced on the command line behaves as if the file had it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "framework/loader/overrides.hpp"
#include "tests/cli_support.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

LoadOptions with_set(std::vector<std::string> args) {
  LoadOptions o = source_tree_includes();
  for (const auto& a : args) o.set.push_back(parse_override(a));
  return o;
}

nlohmann::json& block_named(nlohmann::json& d, const std::string& name) {
  for (auto& b : d["blocks"])
    if (b["name"] == name) return b;
  throw std::runtime_error("no block " + name);
}

const nlohmann::json& flat_params(const DiagramSpec& spec, const std::string& name) {
  for (const auto& b : spec.blocks)
    if (b.name == name) return b.params;
  throw std::runtime_error("no block " + name);
}

TEST(Overrides, AValueSetOnTheCommandLineEqualsTheSameValueInTheFile) {
  const std::string file = source_path("diagrams/fig5_nmpc_estimator49.json");
  // The exposed L of the controller, a parameter inside it, a simulation setting, a vector.
  const LoadedDiagram set = load_diagram(
      file, registry(),
      with_set({"controller.L=70", "controller/law.tau_r=2e-3", "simulation.t_final=0.3", "plant.q0=[0.05,0]"}));
  nlohmann::json j = read_json("diagrams/fig5_nmpc_estimator49.json");
  block_named(j, "controller")["params"]["L"] = 70;
  block_named(j, "controller")["params"]["law.tau_r"] = 2e-3;
  block_named(j, "plant")["params"]["q0"] = {0.05, 0};
  j["simulation"]["t_final"] = 0.3;
  const LoadedDiagram edited = load_diagram_text(j.dump(), registry(), file, source_tree_includes());

  EXPECT_EQ(flat_params(set.spec, "controller/estimator")["L"], 70);
  EXPECT_EQ(flat_params(set.spec, "controller/law")["tau_r"], 2e-3);
  EXPECT_EQ(set.spec.simulation.t_final, 0.3);
  const SimulationResult a = simulate(*set.diagram, set.spec.simulation);
  const SimulationResult b = simulate(*edited.diagram, edited.spec.simulation);
  ASSERT_TRUE(a.complete) << a.failure;
  EXPECT_EQ(a.t_reached, 0.3);
  ASSERT_EQ(a.x_final.size(), b.x_final.size());
  for (Eigen::Index i = 0; i < a.x_final.size(); ++i) EXPECT_EQ(a.x_final[i], b.x_final[i]) << i;
  // ... and differs from the diagram as shipped (the overrides did something).
  LoadOptions only_time = with_set({"simulation.t_final=0.3"});
  const LoadedDiagram plain = load_diagram(file, registry(), only_time);
  const SimulationResult c = simulate(*plain.diagram, plain.spec.simulation);
  EXPECT_NE(c.x_final[0], a.x_final[0]);
}

// A key inside an object parameter: the ode block's constants (what a sweep over mu sets).
TEST(Overrides, AKeyInsideAnObjectParameterIsSetAndTheRestKept) {
  const std::string file = source_path("diagrams/stiff/van_der_pol.json");
  const LoadedDiagram set = load_diagram(file, registry(), with_set({"vdp.constants.mu=10", "simulation.t_final=0.5"}));
  EXPECT_EQ(flat_params(set.spec, "vdp")["constants"], (nlohmann::json{{"mu", 10}}));
  nlohmann::json j = read_json("diagrams/stiff/van_der_pol.json");
  block_named(j, "vdp")["params"]["constants"]["mu"] = 10;
  j["simulation"]["t_final"] = 0.5;
  const LoadedDiagram edited = load_diagram_text(j.dump(), registry(), file, source_tree_includes());
  const SimulationResult a = simulate(*set.diagram, set.spec.simulation);
  const SimulationResult b = simulate(*edited.diagram, edited.spec.simulation);
  ASSERT_TRUE(a.complete) << a.failure;
  EXPECT_EQ(a.x_final, b.x_final);
  // A new key is added beside the others; a path through a number is an error.
  const LoadedDiagram added = load_diagram(file, registry(), with_set({"vdp.constants.c=2"}));
  EXPECT_EQ(flat_params(added.spec, "vdp")["constants"], (nlohmann::json{{"c", 2}, {"mu", 1000}}));
  expect_input_error([&] { load_diagram(file, registry(), with_set({"vdp.constants.mu.x=1"})); },
                     {"--set vdp.constants.mu.x", "\"vdp.constants.mu\" is number, not an object"});
}

TEST(Overrides, DefaultsThatDependOnASetValueFollowIt) {
  // A diagram without an output_interval: it stays (t_final - t_start) / 1000.
  const std::string text = R"({"name": "i", "blocks": [{"name": "c", "type": "constant", "params": {"value": 1}},
                                                       {"name": "x", "type": "integrator"}],
                               "connections": [{"from": "c.y", "to": "x.u"}], "simulation": {"t_final": 5}})";
  const LoadedDiagram d = load_diagram_text(text, registry(), "test.json", with_set({"simulation.t_final=2"}));
  EXPECT_EQ(d.spec.simulation.t_final, 2.0);
  EXPECT_DOUBLE_EQ(d.spec.simulation.effective_output_interval(), 2.0 / 1000);
  // A later --set of the same name wins; a string that is not JSON is a string.
  const LoadedDiagram e = load_diagram(source_path("diagrams/mass_spring_damper_pd.json"), registry(),
                                       with_set({"simulation.solver=rk4", "simulation.solver=adams"}));
  EXPECT_EQ(e.spec.simulation.solver.method, "adams");
}

TEST(Overrides, ANameThatDoesNotResolveSaysWhatExists) {
  const std::string file = source_path("diagrams/fig5_nmpc_estimator49.json");
  auto problems_of = [&](std::vector<std::string> args) {
    try {
      load_diagram(file, registry(), with_set(std::move(args)));
    } catch (const InputError& e) {
      return e.diagnostics();
    }
    ADD_FAILURE() << "loaded";
    return Diagnostics{};
  };
  // One form for every --set problem: the --set as given, then the reason, with a
  // suggestion from every name that is valid there.
  Diagnostics d = problems_of({"contoller.L=70"});
  EXPECT_TRUE(has_problem(d, "--set contoller.L=70",
                          "no block named \"contoller\" in the diagram (did you mean \"controller\"?) (blocks: ref,"))
      << dump(d);
  d = problems_of({"simulation.t_finall=1"});
  EXPECT_TRUE(has_problem(d, "--set simulation.t_finall=1", "(did you mean \"t_final\"?)")) << dump(d);
  d = problems_of({"simulation.t_final=-1"});
  EXPECT_TRUE(has_problem(d, "--set simulation.t_final=-1", "t_final")) << dump(d);
  d = problems_of({"plant/x.m1=1"});
  EXPECT_TRUE(has_problem(d, "--set plant/x.m1=1", "\"plant\" is a two_link_arm block, not a subsystem")) << dump(d);
  // A parameter the block does not have: the block's own check, said at the --set.
  d = problems_of({"plant.m22=1"});
  EXPECT_TRUE(has_problem(d, "--set plant.m22=1", "unknown parameter \"m22\" (did you mean \"m2\"?)")) << dump(d);
  d = problems_of({"plant.m2=[1,2]"});
  EXPECT_TRUE(has_problem(d, "--set plant.m2=[1,2]", "parameter m2 must be a number")) << dump(d);
  // A subsystem instance: its sampling keys are among the names suggested.
  d = problems_of({"controller.sampletime=2e-4"});
  EXPECT_TRUE(has_problem(d, "--set controller.sampletime=2e-4",
                          "exposes no parameter \"sampletime\" (did you mean \"sample_time\"?)"))
      << dump(d);
  EXPECT_THROW(parse_override("=1"), InputError);
  EXPECT_THROW(parse_override("plant.m2"), InputError);
  EXPECT_EQ(parse_override("law.kind=quintic").value, "quintic");
  EXPECT_EQ(parse_override("plant.q0=[0.1,0]").value, nlohmann::json({0.1, 0}));
}

TEST(Overrides, EveryDiagramCommandTakesSet) {
  const std::string file = source_path("diagrams/mass_spring_damper_pd.json");
  const auto dir = temp_dir("overrides");
  auto r = cli({"run", file, "--set", "simulation.t_final=0.5", "--set", "kp.k=80", "-q", "-o", dir.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto stats = nlohmann::json::parse(slurp(dir / "stats.json"));
  EXPECT_EQ(stats["t_reached"], 0.5);
  EXPECT_THAT(slurp(dir / "diagram.flat.json"), ::testing::HasSubstr("80"));
  for (const char* cmd : {"check", "signals", "stiffness", "linearize", "stability"}) {
    r = cli({cmd, file, "--set", "nosuch.k=1"});
    EXPECT_EQ(r.rc, 2) << cmd;
    EXPECT_THAT(r.err, ::testing::HasSubstr("--set nosuch.k=1: no block named \"nosuch\"")) << cmd;
  }
  r = cli({"check", file, "--set", "kp"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("expected NAME=VALUE"));
}

}  // namespace
}  // namespace blocksim::testing
