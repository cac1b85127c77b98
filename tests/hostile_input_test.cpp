// Hostile input: diagram text never runs as code (gnuplot, a shell), plugin and subsystem
// paths are files where the user says they are, and inputs built to hang or blow up the
// loader fail fast with a clear error.
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>

#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>

#include "app/plot.hpp"
#include "tests/cli_support.hpp"
#include "tests/test_support.hpp"

extern char** environ;

namespace blocksim::testing {
namespace {

namespace fs = std::filesystem;

// Text that an interpreter would act on if it were pasted into a script unescaped.
std::vector<std::string> hostile_texts(const fs::path& marker) {
  const std::string m = marker.string();
  return {"it's a 'quoted' title",
          "back\\slash \\n \\' \\\\",
          "!touch " + m,
          "`touch " + m + "`",
          "system(\"touch " + m + "\")",
          "x' . system('touch " + m + "') . '",
          "@macro $1 \"double\" e_1^2 {x} &y",
          "x'; !touch " + m + " #"};
}

TEST(GnuplotText, EveryHostileStringReachesGnuplotAsTheSameText) {
  const fs::path dir = temp_dir("gnuplot_roundtrip");
  fs::create_directories(dir);
  const fs::path marker = dir / "pwned";
  const auto texts = hostile_texts(marker);
  std::ofstream script(dir / "print.gp");
  for (const auto& t : texts) script << "print " << gnuplot_string(t) << "\n";
  script.close();
  // Run the real interpreter on the script and read back what it printed.
  const std::string cmd =
      gnuplot_command() + " " + (dir / "print.gp").string() + " > " + (dir / "out.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir / "out.txt");
  std::string expected;
  for (const auto& t : texts) expected += t + "\n";
  EXPECT_EQ(slurp(dir / "out.txt"), expected);
  EXPECT_FALSE(fs::exists(marker)) << "gnuplot ran a command from a label";
}

TEST(GnuplotText, ControlCharactersAreRefusedNotPasted) {
  const std::vector<std::string> bad_texts = {"a\nb",     "a\rb",   "tab\there", std::string("nul\0x", 5),
                                              "bell\x07", "del\x7f"};
  for (const auto& bad : bad_texts) EXPECT_THROW(gnuplot_string(bad), std::invalid_argument) << bad;
  EXPECT_EQ(gnuplot_string("a'b"), "'a''b'");
}

// A small diagram with one plot whose text fields are given.
nlohmann::json plotted_diagram(const std::string& title, const std::string& ylabel, const std::string& label,
                               const std::string& name = "plotted") {
  nlohmann::json d = nlohmann::json::parse(R"({"name": "x", "blocks": [
      {"name": "src", "type": "constant", "params": {"value": [1]}},
      {"name": "int", "type": "integrator", "params": {"size": 1}}],
    "connections": [{"from": "src.y", "to": "int.u"}],
    "simulation": {"t_final": 1, "output_interval": 0.1},
    "plots": [{"file": "p.png", "panels": [{"series": [{"signal": "int.y[0]"}]}]}]})");
  d["name"] = name;
  d["plots"][0]["title"] = title;
  d["plots"][0]["panels"][0]["ylabel"] = ylabel;
  d["plots"][0]["panels"][0]["series"][0]["label"] = label;
  return d;
}

TEST(GnuplotText, RunPlotWithHostileTitlesLabelsAndOutputFolderRunsNothing) {
  const fs::path dir = temp_dir("hostile_plot");
  fs::create_directories(dir);
  const fs::path marker = dir / "pwned";
  const auto texts = hostile_texts(marker);
  for (std::size_t i = 0; i < texts.size(); ++i) {
    const fs::path file = dir / ("d" + std::to_string(i) + ".json");
    std::ofstream(file) << plotted_diagram(texts[i], texts[i], texts[i]).dump();
    // The results folder's own name is hostile too: it reaches gnuplot and the process
    // that starts gnuplot (no shell may see it).
    const fs::path out = dir / ("r" + std::to_string(i) + "'; touch " + marker.string() + "; '");
    const CliResult r = cli({"run", file.string(), "--out", out.string(), "--plot", "-q"});
    EXPECT_EQ(r.rc, 0) << texts[i] << "\n" << r.err;
    EXPECT_TRUE(fs::exists(out / "p.png")) << texts[i];
    EXPECT_TRUE(fs::exists(out / "diagram.svg")) << texts[i];  // the drawing, with the hostile name in it
    EXPECT_FALSE(fs::exists(marker)) << "a command ran for " << texts[i];
  }
}

TEST(GnuplotText, NewlinesInEveryTextFieldAreInputErrors) {
  const fs::path dir = temp_dir("newline_plot");
  fs::create_directories(dir);
  const fs::path marker = dir / "pwned";
  const std::string evil = "x'\n!touch " + marker.string() + "\n#";
  struct Case {
    nlohmann::json diagram;
    std::string path;
  };
  const std::vector<Case> cases = {
      {plotted_diagram(evil, "y", "l"), "/plots/0/title: title contains a newline"},
      {plotted_diagram("t", evil, "l"), "/plots/0/panels/0/ylabel: ylabel contains a newline"},
      {plotted_diagram("t", "y", evil), "/plots/0/panels/0/series/0/label: label contains a newline"},
      {plotted_diagram("t", "y", "l", evil), "/name: name contains a newline"}};
  for (const auto& c : cases) {
    const fs::path file = dir / "d.json";
    std::ofstream(file) << c.diagram.dump();
    const CliResult r = cli({"run", file.string(), "--out", (dir / "r").string(), "--plot", "-q"});
    EXPECT_EQ(r.rc, 2) << r.err;
    EXPECT_THAT(r.err, ::testing::HasSubstr(c.path));
    EXPECT_FALSE(fs::exists(marker));
  }
  // `blocksim plot` re-reads diagram.json from a results folder: a doctored one is refused.
  const fs::path file = dir / "ok.json";
  std::ofstream(file) << plotted_diagram("t", "y", "l").dump();
  ASSERT_EQ(cli({"run", file.string(), "--out", (dir / "ok").string(), "-q"}).rc, 0);
  std::ofstream(dir / "ok" / "diagram.json") << plotted_diagram(evil, "y", "l").dump();
  CliResult r = cli({"plot", (dir / "ok").string()});
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr("/plots/0/title: title contains a newline"));
  std::ofstream(dir / "ok" / "diagram.json") << plotted_diagram("t", "y", "l").dump();
  r = cli({"plot", (dir / "ok").string(), "--labels", evil});
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr("--labels: label 1 contains a newline"));
  EXPECT_FALSE(fs::exists(marker));
}

TEST(ResultsFolder, AnOutPathThatIsAFileIsBadInputBeforeTheRun) {
  const fs::path dir = temp_dir("out_is_file");
  fs::create_directories(dir);
  std::ofstream(dir / "taken") << "not a folder";
  const CliResult r =
      cli({"run", source_path("diagrams/fig5_nmpc_estimator49.json"), "--out", (dir / "taken").string()});
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr("exists and is not a folder"));
  EXPECT_EQ(slurp(dir / "taken"), "not a folder");
}

// A diagram's plugin that is not where the diagram says: found by file name in
// --plugin-path or BLOCKSIM_PLUGIN_PATH, or given by --plugin; else named with where it was
// looked for.
TEST(PluginPaths, ADiagramsPluginIsFoundInThePluginPathOrGivenOnTheCommandLine) {
  const fs::path dir = temp_dir("plugin_search");
  fs::create_directories(dir / "lib");
  fs::create_directories(dir / "d");
  fs::copy_file(GOOD_PLUGIN_PATH, dir / "lib" / "libgood.so");
  const std::string diagram = (dir / "d" / "x.json").string();
  std::ofstream(diagram) << R"({"name": "x", "plugins": ["../build/libgood.so"], "blocks": [
    {"name": "s", "type": "plugin_state_space", "params": {"A": [[-1]], "B": [[0]], "C": [[1]], "x0": [1]}},
    {"name": "zero", "type": "constant", "params": {"value": 0}}],
    "connections": [{"from": "zero.y", "to": "s.u"}]})";
  CliResult r = cli({"check", diagram});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("/plugins/0: plugin ../build/libgood.so: no such file (looked next to the "
                                          "diagram; --plugin FILE loads it from elsewhere"));
  r = cli({"check", diagram, "--plugin-path", (dir / "nothing").string(), "--plugin-path", (dir / "lib").string()});
  EXPECT_EQ(r.rc, 0) << r.err;
  ::setenv("BLOCKSIM_PLUGIN_PATH", ("/nonexistent::" + (dir / "lib").string()).c_str(), 1);
  r = cli({"check", diagram});
  ::unsetenv("BLOCKSIM_PLUGIN_PATH");
  EXPECT_EQ(r.rc, 0) << r.err;
  r = cli({"check", diagram, "--plugin", (dir / "lib" / "libgood.so").string()});
  EXPECT_EQ(r.rc, 0) << r.err;
  // --plugin by file name, from the plugin path.
  r = cli({"blocks", "--plugin", "libgood.so", "--plugin-path", (dir / "lib").string()});
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr((dir / "lib" / "libgood.so").string()));
}

TEST(PluginPaths, ALibraryNameIsNeverLookedUpOnTheSystemSearchPath) {
  // libz is on every Debian system's search path; "libz.so.1" must not load it.
  CliResult r = cli({"blocks", "--plugin", "libz.so.1"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("plugin libz.so.1: no such file"));
  EXPECT_THAT(r.err, ::testing::HasSubstr("; never library names looked up on the system's search path"));
  // A file of that name in the working directory is the one loaded.
  const fs::path dir = temp_dir("plugin_cwd");
  fs::create_directories(dir);
  fs::copy_file(GOOD_PLUGIN_PATH, dir / "libgood.so");
  const fs::path old = fs::current_path();
  fs::current_path(dir);
  r = cli({"blocks", "--plugin", "libgood.so"});
  fs::current_path(old);
  EXPECT_EQ(r.rc, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr((dir / "libgood.so").string()));
}

// Writes a diagram that uses `sub` as a subsystem (the path as written in the file).
void write_user(const fs::path& file, const std::string& sub) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << nlohmann::json{
      {"name", "user"},
      {"blocks",
       {{{"name", "src"}, {"type", "constant"}, {"params", {{"value", {1.0}}}}}, {{"name", "s"}, {"subsystem", sub}}}},
      {"connections",
       {{{"from", "src.y"},
         {"to", "s.u"}}}}}.dump();
}

void write_passthrough(const fs::path& file) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << R"({"name": "pass", "interface": {"inputs": {"u": "g.u"}, "outputs": {"y": "g.y"}},
    "blocks": [{"name": "g", "type": "gain", "params": {"k": 2}}]})";
}

TEST(SubsystemPaths, OnlyJsonFilesUnderTheDiagramsFolderOrAnIncludePath) {
  const fs::path dir = temp_dir("subsystem_rule");
  write_passthrough(dir / "lib" / "pass.json");
  write_passthrough(dir / "top" / "inner" / "pass.json");
  // Inside the diagram's folder: fine.
  write_user(dir / "top" / "ok.json", "inner/pass.json");
  EXPECT_EQ(cli({"check", (dir / "top" / "ok.json").string()}).rc, 0);
  // Climbing out, or an absolute path elsewhere: refused, unless the folder is included.
  for (const std::string& sub : {std::string("../lib/pass.json"), (dir / "lib" / "pass.json").string()}) {
    write_user(dir / "top" / "out.json", sub);
    CliResult r = cli({"check", (dir / "top" / "out.json").string()});
    EXPECT_EQ(r.rc, 2) << sub;
    EXPECT_THAT(r.err, ::testing::HasSubstr("is outside the folders subsystems may come from"));
    EXPECT_THAT(r.err, ::testing::HasSubstr("--include-path"));
    r = cli({"check", (dir / "top" / "out.json").string(), "--include-path", (dir / "lib").string()});
    EXPECT_EQ(r.rc, 0) << r.err;
  }
  // A symbolic link inside the folder that points outside it is outside.
  fs::create_symlink(dir / "lib" / "pass.json", dir / "top" / "link.json");
  write_user(dir / "top" / "via_link.json", "link.json");
  CliResult r = cli({"check", (dir / "top" / "via_link.json").string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("is outside the folders"));
  // Not a .json file.
  write_user(dir / "top" / "passwd.json", "/etc/passwd");
  r = cli({"check", (dir / "top" / "passwd.json").string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("is not a .json file"));
}

TEST(SubsystemPaths, AFileThatIsNotJsonIsQuotedOnlyAsAShortEscapedSnippet) {
  const fs::path dir = temp_dir("subsystem_secret");
  fs::create_directories(dir);
  const std::string secret = "root:$6$SECRETSECRETSECRETSECRETSECRETSECRET:19000:0:99999:7:::\x01\x02";
  std::ofstream(dir / "secret.json") << secret;
  write_user(dir / "d.json", "secret.json");
  const CliResult r = cli({"check", (dir / "d.json").string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("not valid JSON"));
  EXPECT_THAT(r.err, ::testing::Not(::testing::HasSubstr("SECRETSECRETSECRET")));
  EXPECT_THAT(r.err, ::testing::Not(::testing::HasSubstr("\x01")));
}

TEST(SubsystemPaths, DeepNestingIsAnErrorNotAStackOverflow) {
  const fs::path dir = temp_dir("deep_nesting");
  constexpr int kDepth = 4000;
  for (int i = 0; i < kDepth; ++i) {
    const fs::path f = dir / ("s" + std::to_string(i) + ".json");
    if (i + 1 < kDepth) {
      fs::create_directories(dir);
      std::ofstream(f) << R"({"name": "s", "interface": {"inputs": {"u": "in.u"}, "outputs": {"y": "in.y"}},
        "blocks": [{"name": "in", "subsystem": "s)"
                       << i + 1 << R"(.json"}]})";
    } else {
      write_passthrough(f);
    }
  }
  write_user(dir / "top.json", "s0.json");
  const CliResult r = cli({"check", (dir / "top.json").string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("subsystems are nested more than 64 levels deep"));
}

TEST(SubsystemPaths, ExponentialExpansionStopsAtTheBlockLimitWithTheIncludeChain) {
  const fs::path dir = temp_dir("exponential");
  fs::create_directories(dir);
  constexpr int kLevels = 21;  // each file includes the next twice: 2^20 blocks
  for (int i = 0; i < kLevels; ++i) {
    const fs::path f = dir / ("e" + std::to_string(i) + ".json");
    if (i + 1 < kLevels)
      std::ofstream(f) << R"({"name": "e", "interface": {"inputs": {"u": ["a.u", "b.u"]}, "outputs": {"y": "a.y"}},
        "blocks": [{"name": "a", "subsystem": "e)"
                       << i + 1 << R"(.json"}, {"name": "b", "subsystem": "e)" << i + 1 << R"(.json"}]})";
    else
      write_passthrough(f);
  }
  write_user(dir / "top.json", "e0.json");
  LoadOptions o;
  o.max_blocks = 5000;
  try {
    load_diagram((dir / "top.json").string(), registry(), o);
    ADD_FAILURE() << "loaded";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("past 5000 blocks made while flattening"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("e0.json -> "));
  }
}

// A level is counted before it is built: with a limit of 20000 blocks, 21 instances of a
// 1000-block file are refused from the count, before any instance's blocks are made, and
// name the instance that crosses the limit; 20 of them load. Each file is read and flattened once
// per level, and every instance gets its own copy (its own parameter value here).
TEST(SubsystemPaths, ALevelPastTheBlockLimitIsRefusedBeforeAnyBlockIsMade) {
  using nlohmann::json;
  const fs::path dir = temp_dir("wide_level");
  fs::create_directories(dir);
  json mid = {{"name", "mid"},
              {"interface", {{"outputs", {{"y", "c0.y"}}}, {"params", {{"v", "c0.value"}}}}},
              {"blocks", json::array()}};
  for (int i = 0; i < 1000; ++i)
    mid["blocks"].push_back({{"name", "c" + std::to_string(i)}, {"type", "constant"}, {"params", {{"value", 1.0}}}});
  std::ofstream(dir / "mid.json") << mid.dump();
  auto top = [&](int n) {
    json t = {{"name", "top"}, {"blocks", json::array()}, {"simulation", {{"t_final", 0.01}}}};
    for (int i = 0; i < n; ++i)
      t["blocks"].push_back({{"name", "s" + std::to_string(i)}, {"subsystem", "mid.json"}, {"params", {{"v", i}}}});
    const fs::path f = dir / ("top" + std::to_string(n) + ".json");
    std::ofstream(f) << t.dump();
    return f.string();
  };
  LoadOptions o;
  o.max_blocks = 20000;
  try {
    load_diagram(top(21), registry(), o);
    ADD_FAILURE() << "loaded";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("/blocks/20/subsystem: subsystem \"s20\""));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("past 20000 blocks made while flattening"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("counted before any was made"));
  }
  const LoadedDiagram d = load_diagram(top(20), registry(), o);
  EXPECT_EQ(d.diagram->num_blocks(), 20000);
  for (int i : {0, 1, 19})
    EXPECT_EQ(d.spec.blocks[static_cast<std::size_t>(i) * 1000].params["value"], i) << "instance " << i;
  fs::remove_all(dir);
}

TEST(NonRegularFiles, AFifoAsDiagramOrSubsystemIsRefusedWithoutBlocking) {
  const fs::path dir = temp_dir("fifo");
  fs::create_directories(dir);
  ASSERT_EQ(mkfifo((dir / "pipe.json").c_str(), 0600), 0);
  CliResult r = cli({"check", (dir / "pipe.json").string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("is not a regular file"));
  write_user(dir / "d.json", "pipe.json");
  r = cli({"check", (dir / "d.json").string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("is not a regular file"));
}

TEST(HostileInput, NonFiniteNumbersAreRefusedByEveryOptionNamingIt) {
  const std::string fig5 = std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_nmpc_estimator49.json";
  const std::vector<std::vector<std::string>> cases = {
      {"linearize", fig5, "--state", "nan"},
      {"linearize", fig5, "--state", "0", "1", "inf"},
      {"stability", fig5, "--q", "nan"},
      {"check-jacobian", fig5, "--tolerance", "nan"},
      {"compare", fig5, "--solvers", "bdf", "--inaccurate-above", "nan"},
      {"run", fig5, "--rtol", "-inf"},
      {"run", fig5, "--t-final", "1e999"}};
  for (const auto& c : cases) {
    const auto r = cli(c);
    const std::string& option = c[c.size() - 2].starts_with("--") ? c[c.size() - 2] : c[2];
    EXPECT_EQ(r.rc, kExitBadInput) << c[0] << " " << option;
    EXPECT_THAT(r.err, ::testing::HasSubstr(option + ": must be a finite number")) << r.err;
  }
  const auto seed = cli({"sweep", "--spec", "x.json", "--seed", "-1"});
  EXPECT_EQ(seed.rc, kExitBadInput);
  EXPECT_THAT(seed.err, ::testing::HasSubstr("--seed")) << seed.err;
}

TEST(HostileInput, ControlCharactersInNamesAndKeysReachNoMessageRaw) {
  const fs::path dir = temp_dir("control_chars");
  fs::create_directories(dir);
  // ESC [31m (red), BEL, backspace: in a block name, an unknown type, a parameter key.
  std::ofstream(dir / "d.json") << R"({"name": "x", "blocks": [
      {"name": "a\u001b[31mred", "type": "no\u0007such"},
      {"name": "g", "type": "gain", "params": {"k\u0008ey": 1}}]})";
  const auto r = cli({"check", (dir / "d.json").string()});
  EXPECT_EQ(r.rc, kExitBadInput);
  for (const char c : {'\x1b', '\x07', '\x08'}) EXPECT_EQ(r.err.find(c), std::string::npos) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr("\\x1b")) << r.err;
  fs::remove_all(dir);
}

TEST(HostileInput, SigintWhileGnuplotRunsStopsGnuplotAndTheProgram) {
  const fs::path dir = temp_dir("sigint_gnuplot");
  fs::create_directories(dir);
  const std::string fig5 = std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_nmpc_estimator49.json";
  ASSERT_EQ(cli({"run", fig5, "--out", (dir / "r").string(), "--t-final", "0.1", "-q"}).rc, 0);
  // A "gnuplot" that never ends: it writes its pid, then sleeps.
  std::ofstream(dir / "slow_gnuplot") << "#!/bin/sh\necho $$ > '" << (dir / "pid").string() << "'\nexec sleep 60\n";
  fs::permissions(dir / "slow_gnuplot", fs::perms::owner_all);
  // blocksim plot, a child of this process (so that its end is seen by waitpid).
  const std::string env = "BLOCKSIM_GNUPLOT=" + (dir / "slow_gnuplot").string();
  std::vector<char*> envp;
  for (char** e = environ; *e; ++e) envp.push_back(*e);
  envp.push_back(const_cast<char*>(env.c_str()));
  envp.push_back(nullptr);
  const std::string exe = BLOCKSIM_EXE, run_dir = (dir / "r").string(), err_file = (dir / "err").string();
  std::vector<char*> argv = {const_cast<char*>(exe.c_str()), const_cast<char*>("plot"),
                             const_cast<char*>(run_dir.c_str()), nullptr};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  pid_t blocksim = 0;
  ASSERT_EQ(posix_spawn(&blocksim, exe.c_str(), &fa, nullptr, argv.data(), envp.data()), 0);
  posix_spawn_file_actions_destroy(&fa);
  for (int i = 0; i < 1500 && !fs::exists(dir / "pid"); ++i) ::usleep(20000);  // gnuplot started
  ASSERT_TRUE(fs::exists(dir / "pid"));
  ::usleep(100000);  // the pid file is written before it is complete
  const pid_t gnuplot = std::stoi(slurp(dir / "pid"));
  ASSERT_EQ(::kill(blocksim, SIGINT), 0);
  int status = 0;
  bool ended = false;
  for (int i = 0; i < 100 && !ended; ++i) {  // 10 s at most (it takes about 0.1 s)
    ::usleep(100000);
    ended = ::waitpid(blocksim, &status, WNOHANG) == blocksim;
  }
  if (!ended) {
    ::kill(blocksim, SIGKILL);
    ::waitpid(blocksim, &status, 0);
  }
  EXPECT_TRUE(ended) << "blocksim went on waiting for gnuplot after SIGINT";
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) != 0) << status;
  ::usleep(200000);
  EXPECT_NE(::kill(gnuplot, 0), 0) << "gnuplot outlived the stop";
  EXPECT_THAT(slurp(dir / "err"), ::testing::HasSubstr("was interrupted"));
  ::kill(gnuplot, SIGKILL);
  fs::remove_all(dir);
}

// SIGINT while a large diagram loads (600 instances of a 1000-block file: seconds of
// flattening and building) ends the load at once with the reason, exit code 1; without
// the checks the load would finish and say ok.
TEST(HostileInput, SigintWhileLoadingStopsTheLoad) {
  const fs::path dir = temp_dir("sigint_loading");
  fs::create_directories(dir);
  {
    std::ofstream mid(dir / "mid.json");
    mid << R"({"name": "mid", "interface": {"outputs": {"y": "c0.y"}}, "blocks": [)";
    for (int i = 0; i < 1000; ++i)
      mid << (i ? "," : "") << R"({"name": "c)" << i << R"(", "type": "constant", "params": {"value": 1}})";
    mid << "]}";
    std::ofstream top(dir / "top.json");
    top << R"({"name": "top", "blocks": [)";
    for (int i = 0; i < 600; ++i) top << (i ? "," : "") << R"({"name": "s)" << i << R"(", "subsystem": "mid.json"})";
    top << "]}";
  }
  const std::string exe = BLOCKSIM_EXE, top = (dir / "top.json").string(), err_file = (dir / "err").string();
  std::vector<char*> argv = {const_cast<char*>(exe.c_str()), const_cast<char*>("check"), const_cast<char*>(top.c_str()),
                             nullptr};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  pid_t blocksim = 0;
  ASSERT_EQ(posix_spawn(&blocksim, exe.c_str(), &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  ::usleep(300000);  // reading the two files takes milliseconds: it is flattening by now
  ASSERT_EQ(::kill(blocksim, SIGINT), 0);
  int status = 0;
  bool ended = false;
  for (int i = 0; i < 300 && !ended; ++i) {  // 30 s at most (it takes milliseconds)
    ::usleep(100000);
    ended = ::waitpid(blocksim, &status, WNOHANG) == blocksim;
  }
  if (!ended) {
    ::kill(blocksim, SIGKILL);
    ::waitpid(blocksim, &status, 0);
  }
  ASSERT_TRUE(ended) << "blocksim went on loading after SIGINT";
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 1) << status;
  EXPECT_THAT(slurp(dir / "err"), ::testing::HasSubstr("stopped (SIGINT or SIGTERM) while "));
  fs::remove_all(dir);
}

TEST(HostileInput, AHugeArrayIsRefusedBeforeParsing) {
  // 30 million numbers in 60 MB (under the 64 MiB file limit): parsed, they would take
  // gigabytes; the value count is checked first, in one pass over the text.
  const fs::path dir = temp_dir("huge_array");
  fs::create_directories(dir);
  std::string text = R"({"name": "big", "blocks": [{"name": "c", "type": "constant", "params": {"value": [0)";
  text.reserve(text.size() + 60'000'100);
  for (int i = 1; i < 30'000'000; ++i) text += ",0";
  text += "]}}]}";
  { std::ofstream(dir / "big.json", std::ios::binary) << text; }
  const auto r = cli({"check", (dir / "big.json").string()});
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_NE(
      r.err.find("more than 2000000 JSON values (the file is 57 MiB): too large for a diagram, refused before parsing"),
      std::string::npos)
      << r.err.substr(0, 300);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace blocksim::testing
