// The files blocksim writes: no link, FIFO or file already at a name is ever followed,
// truncated or reused, and only the files blocksim listed in its own manifest (or a
// sweep's own files) are ever removed. Each test plants what a hostile or careless user
// could leave in a folder and checks that a file outside the folder is untouched.
#include <sys/stat.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "app/commands.hpp"
#include "tests/cli_support.hpp"

namespace blocksim::testing {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using ::testing::HasSubstr;

const char* const kPrecious = "precious: not blocksim's to write\n";

// A folder with a victim file outside the results folder and a small diagram.
struct Scene {
  fs::path dir, victim, diagram, out;
  explicit Scene(const std::string& name) : dir(temp_dir(name)) {
    fs::create_directories(dir);
    victim = dir / "victim.txt";
    std::ofstream(victim) << kPrecious;
    diagram = dir / "d.json";
    std::ofstream(diagram) << R"({"blocksim": 1, "name": "small",
      "blocks": [{"name": "wave", "type": "sine", "params": {"amplitude": 2.0, "omega": 3.0}},
                 {"name": "zero", "type": "constant", "params": {"value": 0.0}},
                 {"name": "decay", "type": "state_space", "params": {"A": [[-1]], "B": [[0]], "C": [[1]], "x0": [1]}}],
      "connections": [{"from": "zero.y", "to": "decay.u"}],
      "simulation": {"t_final": 0.5, "output_interval": 0.01}, "log": ["wave.y", "decay.y"]})";
    out = dir / "out";
  }
  ~Scene() { fs::remove_all(dir); }
  bool victim_intact() const { return slurp(victim) == kPrecious; }
  void link(const std::string& name, const fs::path& target) const {
    fs::create_directories(out);
    fs::create_symlink(target, out / name);
  }
  CliResult run(std::vector<std::string> extra = {}) const {
    std::vector<std::string> a = {"run", diagram.string(), "--out", out.string(), "-q"};
    a.insert(a.end(), extra.begin(), extra.end());
    return cli(a);
  }
};

bool is_link(const fs::path& p) { return fs::is_symlink(fs::symlink_status(p)); }

TEST(WrittenFiles, LinksAtEveryTemporaryNameARunCouldPickAreNeverFollowed) {
  Scene s("links_tmp");
  // The names of earlier versions (NAME.tmp) and the first hundred of this process's own
  // (NAME.<pid>-<n>.tmp), for every file a run writes through a temporary file.
  const std::string pid = std::to_string(::getpid());
  for (const char* name : {"stats.json", "diagram.json", ".blocksim-manifest", "signals.mat", "signals.h5"}) {
    s.link(std::string(name) + ".tmp", s.victim);
    for (int n = 0; n < 100; ++n) s.link(std::string(name) + "." + pid + "-" + std::to_string(n) + ".tmp", s.victim);
  }
  const auto r = s.run({"--format", "csv,hdf5,mat"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(s.victim_intact()) << "a run wrote through a link";
  EXPECT_TRUE(is_link(s.out / "stats.json.tmp"));
  const json stats = json::parse(slurp(s.out / "stats.json"));
  EXPECT_TRUE(stats["complete"].get<bool>());
  for (const char* f : {"signals.csv", "signals.h5", "signals.mat", "stats.json", "diagram.json"})
    EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(s.out / f))) << f;
}

TEST(WrittenFiles, ALinkAtAResultNameNoManifestListsRefusesTheFolder) {
  for (const char* name : {"signals.csv", "stats.json", "diagram.json", "signals.h5"}) {
    Scene s(std::string("links_final_") + name);
    s.link(name, s.victim);
    const auto r = s.run({"--format", "csv,hdf5"});
    EXPECT_EQ(r.rc, kExitSimulationFailed) << name;
    EXPECT_THAT(r.err, HasSubstr(std::string("holds ") + name)) << r.err;
    EXPECT_TRUE(s.victim_intact()) << name;
    EXPECT_TRUE(is_link(s.out / name)) << "the user's link was removed: " << name;
  }
}

TEST(WrittenFiles, ALinkPutInPlaceOfAnEarlierRunsFileIsRemovedNotWrittenThrough) {
  Scene s("links_replaced");
  ASSERT_EQ(s.run().rc, 0);
  fs::remove(s.out / "signals.csv");
  fs::create_symlink(s.victim, s.out / "signals.csv");  // the manifest lists signals.csv
  const auto r = s.run();
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(s.victim_intact());
  EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(s.out / "signals.csv")));
}

TEST(WrittenFiles, ALockFileThatIsALinkOrAFifoIsRefusedAndCreatesNothing) {
  Scene s("links_lock");
  const fs::path nowhere = s.dir / "created_by_the_lock";
  s.link(".blocksim.lock", nowhere);
  auto r = s.run();
  EXPECT_EQ(r.rc, kExitSimulationFailed);
  EXPECT_THAT(r.err, HasSubstr("symbolic link"));
  EXPECT_FALSE(fs::exists(nowhere)) << "the lock created its link's target";
  fs::remove(s.out / ".blocksim.lock");
  ASSERT_EQ(::mkfifo((s.out / ".blocksim.lock").c_str(), 0644), 0);
  r = s.run();  // would block forever on a FIFO opened without O_NONBLOCK
  EXPECT_EQ(r.rc, kExitSimulationFailed);
  EXPECT_THAT(r.err, HasSubstr("not a regular file"));
}

TEST(WrittenFiles, AManifestThatIsAFifoIsRefusedWithoutBlocking) {
  Scene s("fifo_manifest");
  fs::create_directories(s.out);
  ASSERT_EQ(::mkfifo((s.out / ".blocksim-manifest").c_str(), 0644), 0);
  const auto r = s.run();
  EXPECT_EQ(r.rc, kExitSimulationFailed);
  EXPECT_THAT(r.err, HasSubstr("not a regular file"));
}

TEST(WrittenFiles, PlotRefusesASignalsFileThatIsAFifoWithoutBlocking) {
  Scene s("fifo_plot");
  ASSERT_EQ(s.run().rc, 0);
  fs::remove(s.out / "signals.csv");
  ASSERT_EQ(::mkfifo((s.out / "signals.csv").c_str(), 0644), 0);
  const auto r = cli({"plot", s.out.string()});
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("signals.csv is not a regular file"));
}

TEST(WrittenFiles, AUsersResultsNamedFilesAreNeverDeleted) {
  Scene s("user_files");
  fs::create_directories(s.out);
  std::ofstream(s.out / "signals.csv") << "t,mine\n0,1\n";
  std::ofstream(s.out / "signals.mat") << "my own MAT file";
  const auto r = s.run({"--format", "hdf5"});
  EXPECT_EQ(r.rc, kExitSimulationFailed);
  EXPECT_THAT(r.err, HasSubstr("blocksim removes only the files it wrote"));
  EXPECT_EQ(slurp(s.out / "signals.csv"), "t,mine\n0,1\n");
  EXPECT_EQ(slurp(s.out / "signals.mat"), "my own MAT file");
  EXPECT_FALSE(fs::exists(s.out / "signals.h5"));
}

TEST(WrittenFiles, DrawReplacesALinkAtItsOutputAndItsTemporaryFilesInsteadOfWritingThroughIt) {
  Scene s("links_draw");
  fs::create_directories(s.out);
  const std::string pid = std::to_string(::getpid());
  for (const char* name : {"d.dot", "d.svg"}) {
    fs::create_symlink(s.victim, s.out / name);
    fs::create_symlink(s.victim, s.out / (std::string(name) + ".dot.tmp"));
    for (int n = 0; n < 50; ++n)
      fs::create_symlink(s.victim, s.out / (std::string(name) + "." + pid + "-" + std::to_string(n) + ".tmp"));
  }
  for (const char* name : {"d.dot", "d.svg"}) {
    const auto r = cli({"draw", s.diagram.string(), "--out", (s.out / name).string()});
    ASSERT_EQ(r.rc, 0) << r.err;
    EXPECT_TRUE(s.victim_intact()) << name;
    EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(s.out / name))) << name;
    EXPECT_THAT(slurp(s.out / name), HasSubstr(std::string(name) == "d.dot" ? "digraph" : "<svg"));
  }
}

// A sweep of four runs over the small diagram's amplitude.
fs::path write_sweep(const Scene& s) {
  std::ofstream(s.dir / "spec.json") << R"({"diagram": "d.json",
    "grid": [{"name": "amp", "param": "wave.amplitude", "values": [1, 2, 3, 4]}],
    "metrics": [{"name": "peak", "kind": "max_abs", "signal": "wave.y[0]"}]})";
  return s.dir / "spec.json";
}

TEST(WrittenFiles, RunsAndSweepsNeverShareAFolder) {
  Scene s("run_vs_sweep");
  const fs::path spec = write_sweep(s);
  ASSERT_EQ(cli({"sweep", "--spec", spec.string(), "-o", (s.dir / "sw").string(), "-q"}).rc, 0);
  auto r = cli({"run", s.diagram.string(), "--out", (s.dir / "sw").string(), "-q"});
  EXPECT_NE(r.rc, 0);
  EXPECT_THAT(r.err, HasSubstr("is a sweep's folder"));
  EXPECT_FALSE(fs::exists(s.dir / "sw" / "stats.json"));
  ASSERT_EQ(s.run().rc, 0);
  r = cli({"sweep", "--spec", spec.string(), "-o", s.out.string(), "-q"});
  EXPECT_NE(r.rc, 0);
  EXPECT_THAT(r.err, HasSubstr("is a run's results folder"));
  EXPECT_FALSE(fs::exists(s.out / "summary.csv"));
}

TEST(WrittenFiles, ASweepLeavesAUsersSummaryAloneAndNeverFollowsLinks) {
  Scene s("sweep_user_files");
  const fs::path spec = write_sweep(s);
  fs::create_directories(s.out);
  std::ofstream(s.out / "summary.csv") << "my,own\n";
  auto r = cli({"sweep", "--spec", spec.string(), "-o", s.out.string(), "-q"});
  EXPECT_NE(r.rc, 0);
  EXPECT_THAT(r.err, HasSubstr("holds summary.csv but no sweep.json"));
  EXPECT_EQ(slurp(s.out / "summary.csv"), "my,own\n");
  // Links at the sweep's temporary names and lock: never written through.
  const fs::path out2 = s.dir / "out2";
  fs::create_directories(out2);
  const std::string pid = std::to_string(::getpid());
  for (const char* name : {"summary.csv", "timings.csv", "sweep.json", "summary.h5"}) {
    fs::create_symlink(s.victim, out2 / (std::string(name) + ".tmp"));
    for (int n = 0; n < 100; ++n)
      fs::create_symlink(s.victim, out2 / (std::string(name) + "." + pid + "-" + std::to_string(n) + ".tmp"));
  }
  r = cli({"sweep", "--spec", spec.string(), "-o", out2.string(), "-q"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(s.victim_intact());
}

TEST(WrittenFiles, ASweepGoesOnWithTheThreadsTheSystemGives) {
  Scene s("sweep_threads");
  // 600 runs (--jobs is at most one thread per run).
  json sweep = {{"diagram", "d.json"},
                {"metrics", json::parse(R"([{"name": "peak", "kind": "max_abs", "signal": "wave.y[0]"}])")}};
  json values = json::array();
  for (int i = 0; i < 600; ++i) values.push_back(1.0 + i);
  sweep["grid"] = json::array({{{"name", "amp"}, {"param", "wave.amplitude"}, {"values", values}}});
  std::ofstream(s.dir / "spec.json") << sweep.dump();
  const fs::path spec = s.dir / "spec.json";
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "the sanitizers reserve terabytes of address space: no ulimit -v leaves room for them";
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
  GTEST_SKIP() << "the sanitizers reserve terabytes of address space: no ulimit -v leaves room for them";
#endif
#endif
  // 600 threads of 8 MiB stacks do not fit in 1.5 GiB of address space: some cannot start.
  const std::string cmd = "ulimit -v 1500000; '" + std::string(BLOCKSIM_EXE) + "' sweep --spec '" + spec.string() +
                          "' -o '" + s.out.string() + "' --jobs 600 -q 2> '" + (s.dir / "err.txt").string() + "'";
  const int rc = std::system(("sh -c \"" + cmd + "\"").c_str());
  const std::string err = slurp(s.dir / "err.txt");
  EXPECT_EQ(rc, 0) << err;
  EXPECT_THAT(err, HasSubstr("job threads could be started")) << err;
  const std::string summary = slurp(s.out / "summary.csv");
  EXPECT_EQ(std::count(summary.begin(), summary.end(), '\n'), 601);  // the header and every run
}

TEST(WrittenFiles, AResumeAfterTheDiagramChangedIsRefused) {
  Scene s("resume_stale");
  const fs::path spec = write_sweep(s);
  ASSERT_EQ(cli({"sweep", "--spec", spec.string(), "-o", s.out.string(), "-q"}).rc, 0);
  // Edit t_final: the runs already in the summary came from the other diagram.
  std::string text = slurp(s.diagram);
  text.replace(text.find("\"t_final\": 0.5"), 14, "\"t_final\": 0.4");
  std::ofstream(s.diagram, std::ios::trunc) << text;
  const auto r = cli({"sweep", "--spec", spec.string(), "-o", s.out.string(), "--resume", "-q"});
  EXPECT_EQ(r.rc, kExitBadInput) << r.err;
  EXPECT_THAT(r.err, HasSubstr("d.json was edited"));
}

TEST(WrittenFiles, SweepMergeRefusesAMergedFolderAndAnOutThatIsAShard) {
  Scene s("merge_bad");
  const fs::path spec = write_sweep(s);
  for (int k = 0; k < 2; ++k)
    ASSERT_EQ(cli({"sweep", "--spec", spec.string(), "--shard", std::to_string(k) + "/2", "-o",
                   (s.dir / ("s" + std::to_string(k))).string(), "-q"})
                  .rc,
              0);
  const std::string s0 = (s.dir / "s0").string(), s1 = (s.dir / "s1").string();
  const std::string shard0 = slurp(s.dir / "s0" / "summary.csv");
  auto r = cli({"sweep-merge", s0, s1, "-o", s0});
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("is one of the shards given"));
  EXPECT_EQ(slurp(s.dir / "s0" / "summary.csv"), shard0) << "the shard was overwritten";
  ASSERT_EQ(cli({"sweep-merge", s0, s1, "-o", (s.dir / "m").string()}).rc, 0);
  r = cli({"sweep-merge", (s.dir / "m").string(), s1, "-o", (s.dir / "m2").string()});
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("is a merged sweep"));
  EXPECT_THAT(r.err, ::testing::Not(HasSubstr("json.exception")));
}

TEST(WrittenFiles, SweepMergeComparesEveryFileTheShardsRead) {
  Scene s("merge_sources");
  const fs::path spec = write_sweep(s);
  ASSERT_EQ(cli({"sweep", "--spec", spec.string(), "--shard", "0/2", "-o", (s.dir / "s0").string(), "-q"}).rc, 0);
  // The second shard's sweep.json lists a subsystem file of another digest: as if the
  // subsystem had been edited between the two shards.
  ASSERT_EQ(cli({"sweep", "--spec", spec.string(), "--shard", "1/2", "-o", (s.dir / "s1").string(), "-q"}).rc, 0);
  json info = json::parse(slurp(s.dir / "s1" / "sweep.json"));
  info["sources"].push_back({{"role", "subsystem"}, {"path", "/x/sub.json"}, {"sha256", "00"}, {"bytes", 1}});
  std::ofstream(s.dir / "s1" / "sweep.json", std::ios::trunc) << info.dump(2);
  const auto r = cli({"sweep-merge", (s.dir / "s0").string(), (s.dir / "s1").string(), "-o", (s.dir / "m").string()});
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("/x/sub.json"));
}

}  // namespace
}  // namespace blocksim::testing
