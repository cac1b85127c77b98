// Reliability: bad command-line options, faults at run time, partial results, signals,
// reproducibility.
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "app/commands.hpp"
#include "blocks/standard_blocks.hpp"
#include "tests/cli_support.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

namespace fs = std::filesystem;

const std::string kMsd = source_path("diagrams/mass_spring_damper_pd.json");

TEST(CommandLine, BadOptionValuesGetExitCode2AndNameTheOption) {
  struct Case {
    std::vector<std::string> args;
    std::string message;
  } cases[] = {
      {{"run", kMsd, "--rtol", "-1"}, "--rtol: rtol must be > 0, got -1"},
      {{"run", kMsd, "--atol", "0"}, "--atol: atol must be > 0, got 0"},
      {{"run", kMsd, "--solver", "magic"}, "--solver: unknown solver \"magic\""},
      {{"run", kMsd, "--solver", "rk4", "--dt", "0"}, "--dt: dt must be > 0, got 0"},
      {{"run", kMsd, "--t-final", "-1"}, "--t-final: t_final must be > t_start"},
      {{"run", kMsd, "--output-interval", "-0.5"}, "--output-interval: output_interval must be >= 0"},
      {{"run", kMsd, "--max-steps", "0"}, "--max-steps: max_steps must be a whole number from 1"},
      {{"run", kMsd, "--max-steps", "99999999999999999999"}, "--max-steps: max_steps must be a whole number from 1 to"},
      {{"run", kMsd, "--max-steps", "3.5"}, "--max-steps: max_steps must be a whole number, got \"3.5\""},
      // Non-finite values: inf is "> 0" and would silently mean "no limit".
      {{"run", kMsd, "--rtol", "inf"}, "--rtol: must be a finite number, got inf"},
      {{"run", kMsd, "--atol", "inf"}, "--atol: must be a finite number"},
      {{"run", kMsd, "--solver", "rk4", "--dt", "inf"}, "--dt: must be a finite number"},
      {{"run", kMsd, "--max-step", "inf"}, "--max-step: must be a finite number"},
      {{"run", kMsd, "--initial-step", "inf"}, "--initial-step: must be a finite number"},
      {{"run", kMsd, "--state-limit", "inf"}, "--state-limit: must be a finite number"},
      {{"run", kMsd, "--t-final", "inf"}, "--t-final: must be a finite number"},
      {{"run", kMsd, "--t-start", "-inf"}, "--t-start: must be a finite number"},
      {{"run", kMsd, "--t-start", "-1e308", "--t-final", "1e308"}, "is not a finite time span"},
      // Fixed steps that would silently take no step, or steps the time cannot resolve.
      {{"run", kMsd, "--solver", "rk4", "--dt", "1e10"}, "--dt: dt = 1e+10 is larger than the time span"},
      {{"run", kMsd, "--solver", "euler", "--dt", "1e300"}, "is larger than the time span"},
      {{"run", kMsd, "--solver", "rk4", "--t-start", "1e16", "--t-final", "1.00000000001e16", "--dt", "1e-3"},
       "--dt: dt = 0.001 is below the resolution of the time near t = 1e+16"},
      {{"run", kMsd, "--rtol", "abc"}, "--rtol"},
      {{"run", kMsd, "--no-such-option"}, "no-such-option"},
      {{"run"}, "blocksim run: diagram is required"},
      {{"run", kMsd, "--rtol", "x"}, "blocksim run: Could not convert: --rtol = x"},
      {{"frobnicate"}, "frobnicate"},
      {{"run", "/nonexistent/d.json"}, "/nonexistent/d.json: no such file"},
      {{"run", source_path("diagrams")}, "is a directory, not a diagram file"},
      {{"compare", kMsd, "--solvers", "bdf:rtol=-1"}, "--solvers: \"bdf:rtol=-1\": rtol must be > 0"},
      {{"stiffness", kMsd, "--times", "99"}, "--times: 99 is outside (t_start, t_final]"},
      {{"plot", "/nonexistent"}, "no signals.csv here"},
      {{"blocks", "warp"}, "unknown block type \"warp\""},
  };
  for (const auto& c : cases) {
    const CliResult r = cli(c.args);
    EXPECT_EQ(r.rc, 2) << c.args[0] << " " << (c.args.size() > 2 ? c.args[2] : "") << "\n" << r.err;
    EXPECT_THAT(r.err, ::testing::HasSubstr(c.message));
  }
}

TEST(CommandLine, HelpWorksEverywhere) {
  for (const char* sub : {"", "run", "check", "blocks", "plot", "compare", "stiffness"}) {
    std::vector<std::string> args;
    if (*sub) args.push_back(sub);
    args.push_back("--help");
    const CliResult r = cli(args);
    EXPECT_EQ(r.rc, 0) << sub;
    EXPECT_THAT(r.out, ::testing::HasSubstr("Usage")) << sub;
  }
}

// The subcommands `blocksim --help` lists, read from its "Subcommands:" section.
std::vector<std::string> listed_subcommands() {
  const CliResult r = cli({"--help"});
  std::vector<std::string> names;
  std::istringstream in(r.out.substr(r.out.find("Subcommands:")));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line) && line.size() > 2 && line[0] == ' ')
    names.push_back(line.substr(2, line.find(' ', 2) - 2));
  return names;
}

TEST(CommandLine, UnknownCommandListsEveryCommandTheParserHas) {
  const std::vector<std::string> names = listed_subcommands();
  ASSERT_GE(names.size(), 14u);
  const CliResult r = cli({"warp", "x.json"});
  EXPECT_EQ(r.rc, 2);
  std::string expected;
  for (const auto& n : names) expected += (expected.empty() ? "" : ", ") + n;
  EXPECT_THAT(r.err, ::testing::HasSubstr("unknown command \"warp\" (commands: " + expected + ";"));
  for (const auto& n : names) {  // each answers --help
    const CliResult h = cli({n, "--help"});
    EXPECT_EQ(h.rc, 0) << n;
    EXPECT_THAT(h.out, ::testing::HasSubstr("Usage")) << n;
  }
}

TEST(CommandLine, PluginAndSetOptionsGoWithTheCommandsThatLoadDiagrams) {
  for (const auto& n : listed_subcommands()) {
    const std::string help = cli({n, "--help"}).out;
    const bool plugins = n != "plot" && n != "sweep-merge";
    const bool set = plugins && n != "blocks" && n != "schema";
    EXPECT_EQ(help.find("--plugin") != std::string::npos, plugins) << n;
    EXPECT_EQ(help.find("--include-path") != std::string::npos, plugins) << n;
    EXPECT_EQ(help.find("--set") != std::string::npos, set) << n;
  }
}

TEST(CommandLine, UnreadableFileIsABadInput) {
  if (geteuid() == 0) GTEST_SKIP() << "root reads files whatever their permissions";
  const fs::path d = temp_dir("unreadable");
  fs::create_directories(d);
  const fs::path f = d / "d.json";
  fs::copy_file(kMsd, f);
  chmod(f.c_str(), 0);
  const CliResult r = cli({"check", f.string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("cannot be read"));
}

// A block whose output turns NaN at t >= 0.5: a fault the engine must pin down.
class NanAfter final : public Block {
 public:
  explicit NanAfter(const Params&) { declare_output("y", 1, Feedthrough::none()); }
  void calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override {
    y[0] = ctx.time() >= 0.5 ? std::nan("") : 1.0;
  }
  static BlockType type() { return make_block_type<NanAfter>("nan_after", "test", {}); }
};

TEST(RunTimeFaults, NonFiniteOutputNamesBlockPortAndTime) {
  BlockRegistry reg;
  register_standard_blocks(reg);
  reg.add(NanAfter::type());
  for (const char* solver : {"bdf", "rk4"}) {
    LoadedDiagram d = load_diagram_text(std::string(R"({"name": "nan", "blocks": [
        {"name": "bad", "type": "nan_after"}, {"name": "x", "type": "integrator"}],
      "connections": [{"from": "bad.y", "to": "x.u"}],
      "simulation": {"t_final": 1, "output_interval": 0.1, "dt": 0.01, "solver": ")") +
                                            solver + "\"}}",
                                        reg);
    auto r = simulate(*d.diagram, d.spec.simulation);
    EXPECT_FALSE(r.complete) << solver;
    EXPECT_THAT(r.failure, ::testing::HasSubstr("block \"bad\" (nan_after) output \"y\"[0] is NaN at t = 0.5"))
        << solver;
    EXPECT_GE(r.rows(), 5u) << "the rows before the fault are kept";
    EXPECT_NEAR(r.t_reached, 0.5, 0.02) << solver;
  }
}

TEST(RunTimeFaults, TooManyStatesForDenseBdfIsRefusedNotAllocatedAndKluRunsThem) {
  nlohmann::json j = {
      {"name", "big"},
      {"blocks",
       {{{"name", "x"}, {"type", "integrator"}, {"params", {{"size", 100000}}}},
        {{"name", "zero"}, {"type", "constant"}, {"params", {{"value", std::vector<double>(100000, 0.0)}}}}}},
      {"connections", {{{"from", "zero.y"}, {"to", "x.u"}}}},
      {"simulation", {{"t_final", 1.0}, {"output_interval", 0.5}}},
      {"log", {"x.y"}}};
  j["simulation"]["linear_solver"] = "dense";
  auto r = run_json(j);
  EXPECT_FALSE(r.complete);
  EXPECT_THAT(r.failure, ::testing::HasSubstr("100000 states; BDF's dense Newton matrix would need 80 GB"));
  EXPECT_THAT(r.failure, ::testing::HasSubstr("--linear-solver klu"));
  j["simulation"]["jacobian"] = "dq";
  j["simulation"]["linear_solver"] = "auto";
  EXPECT_THAT(run_json(j).failure, ::testing::HasSubstr("80 GB")) << "CVODE's differences need the dense matrix";
  j["simulation"].erase("jacobian");
  j["simulation"].erase("linear_solver");
  const auto sparse = run_json(j);
  EXPECT_TRUE(sparse.complete) << "the defaults choose KLU with the assembled (diagonal) Jacobian: " << sparse.failure;
  j["simulation"]["solver"] = "adams";
  EXPECT_TRUE(run_json(j).complete) << "Adams needs no matrix";
}

TEST(RunTimeFaults, CvodeFailureSaysWhereAndWhatToTry) {
  nlohmann::json d = read_json("diagrams/fig5_nmpc_estimator49.json");
  d["simulation"]["max_steps"] = 5;
  auto r = run_json(d);
  EXPECT_FALSE(r.complete);
  EXPECT_THAT(r.failure, ::testing::HasSubstr("CV_TOO_MUCH_WORK"));
  EXPECT_THAT(r.failure, ::testing::HasSubstr("failed at t = "));
  EXPECT_THAT(r.failure, ::testing::HasSubstr("last step size"));
  EXPECT_THAT(r.failure, ::testing::HasSubstr("Try: a larger max_steps"));
  EXPECT_THAT(r.failure, ::testing::Not(::testing::HasSubstr("bdf solver"))) << "BDF ran: the advice must fit it";
  d["simulation"]["solver"] = "adams";
  EXPECT_THAT(run_json(d).failure, ::testing::HasSubstr("Try: the bdf solver (or dirk) if the diagram is stiff"));
}

// max_steps limits the internal steps of the whole run, so whether a run fits does not
// depend on how often it writes output (CVODE's mxstep counts per output interval).
TEST(RunTimeFaults, MaxStepsCountsTheWholeRunWhateverTheOutputInterval) {
  nlohmann::json d = read_json("diagrams/fig5_nmpc_estimator49.json");
  d.erase("plots");
  const auto free_run = run_json(d);
  ASSERT_TRUE(free_run.complete) << free_run.failure;
  const long steps = free_run.stats.steps;
  ASSERT_GT(steps, 1000);
  for (double interval : {1e-4, 0.5}) {
    d["simulation"]["output_interval"] = interval;
    d["simulation"]["max_steps"] = steps + 5;
    const auto enough = run_json(d);
    EXPECT_TRUE(enough.complete) << "interval " << interval << ": " << enough.failure;
    EXPECT_EQ(enough.stats.steps, steps) << "the output interval changes no step (one-step mode)";
    d["simulation"]["max_steps"] = steps - 5;
    const auto short_of = run_json(d);
    EXPECT_FALSE(short_of.complete) << "interval " << interval << ": " << steps - 5 << " steps cannot finish the run";
    EXPECT_THAT(short_of.failure, ::testing::HasSubstr("max_steps = " + std::to_string(steps - 5)));
  }
}

TEST(RunTimeFaults, AFailedRunKeepsItsRowsAndASecondRunOverwritesCleanly) {
  const fs::path out = temp_dir("failed");
  const std::string diagram = source_path("diagrams/fig5_nmpc_estimator49.json");
  for (int attempt = 0; attempt < 2; ++attempt) {
    const CliResult r = cli({"run", diagram, "--out", out.string(), "--max-steps", "30"});
    EXPECT_EQ(r.rc, 1) << r.err;
    EXPECT_THAT(r.err, ::testing::HasSubstr("simulation failed"));
    const auto stats = nlohmann::json::parse(slurp(out / "stats.json"));
    EXPECT_FALSE(stats["complete"].get<bool>());
    EXPECT_THAT(stats["reason"].get<std::string>(), ::testing::HasSubstr("CV_TOO_MUCH_WORK"));
    const std::string csv = slurp(out / "signals.csv");
    EXPECT_GT(std::count(csv.begin(), csv.end(), '\n'), 2);
    EXPECT_EQ(static_cast<long>(std::count(csv.begin(), csv.end(), '\n')) - 1, stats["rows"].get<long>());
    for (const auto& e : fs::directory_iterator(out)) EXPECT_NE(e.path().extension(), ".tmp") << e.path();
  }
}

class StopSignal : public ::testing::TestWithParam<std::string> {};

TEST_P(StopSignal, StopsTheRunAndKeepsItsResults) {
  const fs::path out = temp_dir("signal_" + GetParam());
  // A run far longer than the signal's delay.
  nlohmann::json d = read_json("diagrams/fig5_nmpc_estimator49.json");
  d["simulation"]["t_final"] = 1e4;
  d["simulation"]["rtol"] = 1e-12;
  d["simulation"]["output_interval"] = 1e-3;
  d.erase("plots");
  fs::create_directories(out);
  std::ofstream(out / "long.json") << d.dump();
  const std::string cmd = "timeout -s " + GetParam() + " --preserve-status 2 " + std::string(BLOCKSIM_EXE) + " run " +
                          (out / "long.json").string() + " -I " + BLOCKSIM_SOURCE_DIR + " --out " +
                          (out / "res").string() + " > /dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 1);
  const auto stats = nlohmann::json::parse(slurp(out / "res" / "stats.json"));
  EXPECT_FALSE(stats["complete"].get<bool>());
  EXPECT_THAT(stats["reason"].get<std::string>(), ::testing::HasSubstr("interrupted by a signal"));
  // What it computed is kept, consistently: as many CSV rows as stats.json says. (How many
  // depends on the machine: under the sanitizers loading alone can take most of the delay.)
  const long rows = stats["rows"].get<long>();
  EXPECT_GE(rows, 1);
  std::ifstream csv(out / "res" / "signals.csv");
  long lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, rows + 1) << "header plus one line per row";
  EXPECT_LT(stats["t_reached"].get<double>(), 1e4);
}

INSTANTIATE_TEST_SUITE_P(RunTimeFaults, StopSignal, ::testing::Values("INT", "TERM"));

TEST(Reproducibility, SameRunInTwoProcessesGivesByteIdenticalSignals) {
  // Two separate processes (two address spaces, two heaps, two sets of static state):
  // nothing a run computes may depend on where memory lands or what ran before.
  const fs::path a = temp_dir("repro_a"), b = temp_dir("repro_b");
  const std::string diagram = source_path("diagrams/fig7_mismatch_estimator49.json");
  for (const auto& out : {a, b}) {
    const std::string cmd = std::string(BLOCKSIM_EXE) + " run " + diagram + " --out " + out.string() + " -q";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  }
  const std::string sa = slurp(a / "signals.csv"), sb = slurp(b / "signals.csv");
  EXPECT_GT(sa.size(), 100000u);
  EXPECT_TRUE(sa == sb) << "signals.csv differs between two identical runs";
}

TEST(Documentation, TheReadmeExampleDiagramLoadsAndRuns) {
  // The diagram-format example in README.md is a real diagram.
  const std::string readme = [] {
    std::ifstream in(source_path("README.md"));
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }();
  const auto section = readme.find("## Diagram format");
  ASSERT_NE(section, std::string::npos);
  const auto start = readme.find("```json\n", section);
  ASSERT_NE(start, std::string::npos);
  const auto end = readme.find("```", start + 8);
  auto r = run_text(readme.substr(start + 8, end - start - 8));
  EXPECT_TRUE(r.complete) << r.failure;
  EXPECT_GT(r.rows(), 100u);
}

}  // namespace
}  // namespace blocksim::testing
