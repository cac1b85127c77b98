// Plugins: every loading error, a plugin block against the same block built in, and the
// out-of-tree example built against the installed package.
#include <dlfcn.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/commands.hpp"
#include "framework/core/plugin.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

namespace fs = std::filesystem;

BlockRegistry standard() {
  BlockRegistry r;
  register_standard_blocks(r);
  return r;
}

void expect_load_error(const std::string& path, const std::string& message) {
  BlockRegistry r = standard();
  const std::size_t before = r.types().size();
  try {
    load_plugin(path, r);
    ADD_FAILURE() << "loaded " << path;
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("plugin " + path + ": " + message));
  }
  EXPECT_EQ(r.types().size(), before) << "a failed plugin leaves the registry as it was";
}

TEST(Plugins, EveryLoadingErrorIsClearAndHarmless) {
  expect_load_error("/nonexistent/libx.so", "no such file");
  const fs::path text = fs::temp_directory_path() / ("blocksim_not_a_library_" + std::to_string(getpid()) + ".so");
  std::ofstream(text) << "this is not an ELF file\n";
  expect_load_error(text.string(), "cannot be loaded as a shared library");
  expect_load_error(NO_ENTRY_PLUGIN_PATH, "has no entry point blocksim_plugin");
  expect_load_error(WRONG_VERSION_PLUGIN_PATH,
                    "was built for plugin API version " + std::to_string(BLOCKSIM_PLUGIN_API_VERSION + 998) +
                        ", this blocksim has version " + std::to_string(BLOCKSIM_PLUGIN_API_VERSION));
  expect_load_error(DUPLICATE_PLUGIN_PATH, "block type \"gain\" is already registered (by built-in)");
  expect_load_error(THROWING_PLUGIN_PATH, "threw while registering its blocks: license server unreachable");
  expect_load_error(BLOCKSIM_SOURCE_DIR, "is a directory");
}

// Whether the plugin is mapped in this process now (the probe takes no lasting reference).
bool plugin_loaded() {
  void* h = dlopen(GOOD_PLUGIN_PATH, RTLD_NOW | RTLD_NOLOAD);
  if (h) dlclose(h);
  return h != nullptr;
}

TEST(Plugins, ABlockKeepsItsPluginLoadedAfterTheRegistryIsGone) {
  ASSERT_FALSE(plugin_loaded()) << "another test of this process loaded the plugin";
  BlockPtr block;
  {
    BlockRegistry r = standard();
    load_plugin(GOOD_PLUGIN_PATH, r);
    block = r.create("plugin_state_space", {{"A", -1.0}, {"B", 1.0}, {"C", 1.0}});
  }
  EXPECT_TRUE(plugin_loaded()) << "the registry's end unloaded the code a live block runs";
  block.reset();
  EXPECT_FALSE(plugin_loaded()) << "the library outlived every block and type made from it";
}

TEST(Plugins, APluginBlockGivesTheSameResultAsTheBuiltInOne) {
  BlockRegistry r = standard();
  load_plugin(GOOD_PLUGIN_PATH, r);
  load_plugin(GOOD_PLUGIN_PATH, r);  // loading twice is harmless
  ASSERT_NE(r.find("plugin_state_space"), nullptr);
  EXPECT_THAT(r.find("plugin_state_space")->origin, ::testing::HasSubstr("good_plugin"));
  std::string text = R"({"name": "osc", "blocks": [{"name": "z", "type": "constant"},
      {"name": "ss", "type": "TYPE", "params": {"A": [[0, 1], [-4, -0.2]], "B": [[0], [1]], "C": [[1, 0]], "x0": [1, 0]}}],
    "connections": [{"from": "z.y", "to": "ss.u"}], "simulation": {"t_final": 3, "rtol": 1e-9}})";
  auto run = [&](const std::string& type) {
    std::string t = text;
    t.replace(t.find("TYPE"), 4, type);
    LoadedDiagram d = load_diagram_text(t, r);
    return simulate(*d.diagram, d.spec.simulation);
  };
  const auto a = run("state_space"), b = run("plugin_state_space");
  ASSERT_TRUE(a.complete && b.complete);
  EXPECT_EQ(a.values, b.values);
  EXPECT_EQ(a.stats.steps, b.stats.steps);
}

TEST(Plugins, DiagramPluginListIsRelativeToTheDiagramAndErrorsHaveAPath) {
  const fs::path dir = fs::temp_directory_path() / ("blocksim_plugin_list_" + std::to_string(getpid()));
  fs::create_directories(dir / "lib");
  fs::copy_file(GOOD_PLUGIN_PATH, dir / "lib" / "libgood.so", fs::copy_options::overwrite_existing);
  std::ofstream(dir / "d.json") << R"({"name": "p", "plugins": ["lib/libgood.so"], "blocks": [
      {"name": "z", "type": "constant"},
      {"name": "ss", "type": "plugin_state_space", "params": {"A": [[-1]], "B": [[1]], "C": [[1]]}}],
    "connections": [{"from": "z.y", "to": "ss.u"}]})";
  EXPECT_NO_THROW(load_diagram((dir / "d.json").string(), standard()));
  std::ofstream(dir / "bad.json") << R"({"name": "p", "plugins": ["lib/missing.so"], "blocks": [
      {"name": "ss", "type": "plugin_state_space"}]})";
  try {
    load_diagram((dir / "bad.json").string(), standard());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_TRUE(has_problem(e.diagnostics(), "/plugins/0", "no such file")) << e.what();
  }
}

TEST(Plugins, ASubsystemsOwnPluginListIsReadRelativeToItsFile) {
  // The subsystem (in sub/) asks for a plugin beside it; the top diagram names none.
  const fs::path dir = fs::temp_directory_path() / ("blocksim_sub_plugin_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "sub" / "lib");
  fs::copy_file(GOOD_PLUGIN_PATH, dir / "sub" / "lib" / "libgood.so", fs::copy_options::overwrite_existing);
  std::ofstream(dir / "sub" / "filter.json") << R"({"name": "filter", "plugins": ["lib/libgood.so"],
    "blocks": [{"name": "ss", "type": "plugin_state_space", "params": {"A": [[-1]], "B": [[1]], "C": [[1]]}}],
    "interface": {"inputs": {"u": "ss.u"}, "outputs": {"y": "ss.y"}}})";
  std::ofstream(dir / "top.json") << R"({"name": "top", "blocks": [
      {"name": "z", "type": "constant", "params": {"value": 1}},
      {"name": "f", "subsystem": "sub/filter.json"}],
    "connections": [{"from": "z.y", "to": "f.u"}], "simulation": {"t_final": 1}})";
  LoadedDiagram d = load_diagram((dir / "top.json").string(), standard());
  ASSERT_EQ(d.spec.plugins.size(), 1u);
  EXPECT_EQ(fs::path(d.spec.plugins[0].file), dir / "sub" / "lib" / "libgood.so");
  // The plugin is among the files the run was made from, with its digest.
  bool recorded = false;
  for (const auto& src : d.spec.sources)
    recorded =
        recorded || (src.role == "plugin" && fs::path(src.path) == fs::canonical(dir / "sub" / "lib" / "libgood.so") &&
                     src.sha256.size() == 64);
  EXPECT_TRUE(recorded);
  // y' = -y + 1 from 0: y(1) = 1 - e^-1.
  SimulationResult r = simulate(*d.diagram, d.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  const int col = r.column("f/ss.y[0]");
  ASSERT_GE(col, 0);
  EXPECT_NEAR(r.at(r.rows() - 1, static_cast<std::size_t>(col)), 1 - std::exp(-1.0), 1e-5);
  // Without the subsystem's list the type is unknown: the list is what made it load.
  std::ofstream(dir / "sub" / "filter.json") << R"({"name": "filter",
    "blocks": [{"name": "ss", "type": "plugin_state_space", "params": {"A": [[-1]], "B": [[1]], "C": [[1]]}}],
    "interface": {"inputs": {"u": "ss.u"}, "outputs": {"y": "ss.y"}}})";
  EXPECT_THROW(load_diagram((dir / "top.json").string(), standard()), InputError);
  fs::remove_all(dir);
}

TEST(Plugins, BlocksCommandListsAPluginsBlocks) {
  const char* argv[] = {"blocksim", "blocks", "--plugin", GOOD_PLUGIN_PATH, "plugin_state_space"};
  std::ostringstream o, e;
  EXPECT_EQ(blocksim_main(5, argv, o, e), 0) << e.str();
  EXPECT_THAT(o.str(), ::testing::HasSubstr("plugin_state_space -- state_space, loaded from a plugin"));
  EXPECT_THAT(o.str(), ::testing::HasSubstr("from: plugin good_plugin"));
  EXPECT_THAT(o.str(), ::testing::HasSubstr("A            matrix"));
}

TEST(PluginExample, BuildsOutOfTreeAgainstTheInstalledPackageAndRuns) {
  const fs::path tmp = fs::temp_directory_path() / ("blocksim_install_" + std::to_string(getpid()));
  fs::remove_all(tmp);
  const std::string prefix = (tmp / "prefix").string(), build = (tmp / "build").string();
  auto sh = [&](const std::string& cmd) {
    const int rc = std::system((cmd + " > " + (tmp / "log.txt").string() + " 2>&1").c_str());
    if (rc != 0) {
      std::ifstream in(tmp / "log.txt");
      std::stringstream ss;
      ss << in.rdbuf();
      ADD_FAILURE() << cmd << "\n" << ss.str();
    }
    return rc == 0;
  };
  fs::create_directories(tmp);
  ASSERT_TRUE(sh("cmake --install " + std::string(BLOCKSIM_BINARY_DIR) + " --prefix " + prefix));
  ASSERT_TRUE(fs::exists(fs::path(prefix) / "include/blocksim/framework/core/block.hpp"));
  // The installed program runs the installed paper diagrams (subsystem paths intact).
  ASSERT_TRUE(sh(prefix + "/bin/blocksim check " + prefix + "/share/blocksim/diagrams/fig5_nmpc_estimator49.json"));
  ASSERT_TRUE(fs::exists(fs::path(prefix) / "share/blocksim/examples/plugin/dc_motor.cpp"));
  ASSERT_TRUE(sh("cmake -S " + source_path("examples/plugin") + " -B " + build + " -DCMAKE_PREFIX_PATH=" + prefix +
                 " -DCMAKE_CXX_COMPILER=" + BLOCKSIM_CXX_COMPILER));
  ASSERT_TRUE(sh("cmake --build " + build));
  // The same example against the build tree (its exported targets), with the same four
  // lines: no C++ standard set by the plugin, blocksim::blocksim carries C++20.
  const std::string build_tree = (tmp / "build-tree").string();
  ASSERT_TRUE(sh("cmake -S " + source_path("examples/plugin") + " -B " + build_tree + " -Dblocksim_DIR=" +
                 std::string(BLOCKSIM_BINARY_DIR) + " -DCMAKE_CXX_COMPILER=" + BLOCKSIM_CXX_COMPILER));
  ASSERT_TRUE(sh("cmake --build " + build_tree));
  EXPECT_TRUE(fs::exists(fs::path(build_tree) / "libdc_motor.so"));
  // The example diagram, pointed at this build of the plugin.
  nlohmann::json d = read_json("examples/plugin/dc_motor_step.json");
  d["plugins"] = {build + "/libdc_motor.so"};
  std::ofstream(tmp / "dc.json") << d.dump();
  ASSERT_TRUE(sh(prefix + "/bin/blocksim run " + (tmp / "dc.json").string() + " --out " + (tmp / "out").string()));
  // tau = Kt V / R (1 - exp(-R (t - t0) / L)) for t >= t0 = 1 ms.
  std::ifstream csv(tmp / "out" / "signals.csv");
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "t,event,voltage.y[0],voltage.y[1],motor.tau[0],motor.tau[1]");
  int checked = 0;
  while (std::getline(csv, line)) {
    double t, v0, v1, tau0, tau1;
    int event;
    ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%d,%lf,%lf,%lf,%lf", &t, &event, &v0, &v1, &tau0, &tau1), 6);
    if (t <= 0.001) continue;
    const double f = 1 - std::exp(-2.0 * (t - 0.001) / 0.01);
    EXPECT_NEAR(tau0, 0.8 * 12 / 2.0 * f, 1e-7) << t;
    EXPECT_NEAR(tau1, 0.8 * 6 / 2.0 * f, 1e-7) << t;
    ++checked;
  }
  EXPECT_GT(checked, 40);
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace blocksim::testing
