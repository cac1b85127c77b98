// Results that stream: the decimal output grid, bounded recorder memory, the event column,
// the results folder (one run, whole, locked), write failures and the progress line.
// The file formats themselves are checked by real readers in results_readers_check.py.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "blocks/standard_blocks.hpp"
#include "cli_support.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/output_grid.hpp"
#include "framework/output/results_folder.hpp"
#include "framework/solve/writer_thread.hpp"
#include "framework/solve/run_context.hpp"
#include "framework/solve/simulator.hpp"
#include "tests/writer_support.hpp"

namespace fs = std::filesystem;
using namespace blocksim;
using blocksim::testing::cli;
using blocksim::testing::slurp;
using blocksim::testing::temp_dir;

namespace {

const std::string kFig5 = std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_nmpc_estimator49.json";

// The decimal number (num / 10^digits) written out and read by strtod: the correctly
// rounded double, computed without the grid's arithmetic.
double decimal(long long num, int digits) {
  std::string s = std::to_string(std::llabs(num));
  if (static_cast<int>(s.size()) <= digits) s.insert(0, static_cast<std::size_t>(digits) + 1 - s.size(), '0');
  s.insert(s.size() - static_cast<std::size_t>(digits), ".");
  return std::strtod(((num < 0 ? "-" : "") + s).c_str(), nullptr);
}

}  // namespace

TEST(OutputGrid, TimesAreTheNearestDoublesToTheDecimalGrid) {
  struct Case {
    double t0, h;
    long long t0_num, h_num;
    int digits;
  };
  for (const Case c : {Case{0.0, 0.1, 0, 1, 1}, Case{0.0, 1e-4, 0, 1, 4}, Case{0.5, 1e-3, 500, 1, 3},
                       Case{-1.0, 0.02, -100, 2, 2}, Case{0.001, 0.25, 1, 250, 3}}) {
    const OutputGrid g(c.t0, c.h);
    EXPECT_TRUE(g.decimal());
    int naive_differs = 0;
    for (long k = 0; k < 200000; k += (k < 1000 ? 1 : 997)) {
      const double want = decimal(c.t0_num + k * c.h_num, c.digits);
      ASSERT_EQ(g.at(k), want) << "t0 = " << c.t0 << ", h = " << c.h << ", k = " << k;
      naive_differs += (c.t0 + static_cast<double>(k) * c.h) != want;
    }
    if (c.h == 0.1) {
      EXPECT_GT(naive_differs, 0) << "t0 + k*h is already exact here: the test shows nothing";
    }
  }
  EXPECT_EQ(OutputGrid(0.0, 0.1).at(39), 3.9);
  // A step that is no short decimal: t0 + k*h.
  const OutputGrid third(0.0, 1.0 / 3.0);
  EXPECT_FALSE(third.decimal());
  EXPECT_EQ(third.at(7), 7 * (1.0 / 3.0));
}

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define BLOCKSIM_UNDER_SANITIZER 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define BLOCKSIM_UNDER_SANITIZER 1
#endif
#endif
#ifndef BLOCKSIM_UNDER_SANITIZER
#define BLOCKSIM_UNDER_SANITIZER 0
#endif

namespace {
// Counts rows and remembers the largest block it was handed.
struct CountingSink final : ResultSink {
  std::size_t rows = 0, largest = 0, capacity = 0, blocks = 0;
  void write(const RowBlock& b) override {
    rows += b.size();
    largest = std::max(largest, b.size());
    capacity = std::max(capacity, b.capacity());
    ++blocks;
  }
};
}  // namespace

TEST(Recorder, HoldsAFixedNumberOfRowsWhateverTheRunLength) {
  BlockRegistry reg;
  register_standard_blocks(reg);
  LoadedDiagram d = load_diagram(std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/mass_spring_damper_pd.json", reg);
  SimulationSettings s = d.spec.simulation;
  s.output_interval = 1e-4;
  CountingSink short_run, long_run;
  s.t_final = s.t_start + 1;
  ASSERT_TRUE(simulate(*d.diagram, s, short_run).complete);
  s.t_final = s.t_start + 20;
  const SimulationResult r = simulate(*d.diagram, s, long_run);
  ASSERT_TRUE(r.complete);
  EXPECT_EQ(long_run.rows, r.rows());
  EXPECT_GT(long_run.rows, 19 * short_run.rows);  // 20x the rows ...
  const std::size_t cap = rows_per_block(d.diagram->logged_width());
  EXPECT_LE(short_run.largest, cap);
  EXPECT_LE(long_run.largest, cap);  // ... through the same fixed-size block
  EXPECT_EQ(long_run.capacity, cap);
  EXPECT_GT(long_run.blocks, 19 * short_run.blocks / 2);
}

TEST(Recorder, PeakMemoryOfARunDoesNotGrowWithItsLength) {
  // Whole processes: 2 s and 40 s of figure 5 at the 1e-4 s grid (20 k and 400 k rows; held
  // in memory the long run's rows would take 77 MB more). CSV and HDF5 stream in bounded
  // memory; MAT (through matio, which writes a version 5 variable only whole) holds its
  // largest variable once at the end: figure 5's 4-wide observer state, rows x 4 doubles
  // (mat_sink.hpp), and nothing more.
  if (BLOCKSIM_UNDER_SANITIZER) GTEST_SKIP() << "a sanitizer's own memory (shadow, quarantine) swamps the figure";
  const fs::path dir = temp_dir("peak");
  struct Peak {
    double mib;
    double rows;
  };
  auto peak = [&](const std::string& tf, const std::string& formats) {
    const fs::path out = dir / (tf + "-" + formats);
    const std::string cmd = std::string(BLOCKSIM_EXE) + " run " + kFig5 + " -q --format " + formats + " --t-final " +
                            tf + " --out " + out.string();
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    const auto stats = nlohmann::json::parse(slurp(out / "stats.json"));
    return Peak{stats.at("peak_memory_mib").get<double>(), stats.at("rows").get<double>()};
  };
  const Peak s = peak("2", "csv,hdf5"), l = peak("40", "csv,hdf5");
  EXPECT_GT(s.mib, 0);
  EXPECT_LT(l.mib - s.mib, 12.0) << "csv,hdf5: 2 s: " << s.mib << " MiB, 40 s: " << l.mib << " MiB";
  const Peak sm = peak("2", "csv,hdf5,mat"), lm = peak("40", "csv,hdf5,mat");
  const double variable_mib = (lm.rows - sm.rows) * 4 * sizeof(double) / (1 << 20);
  // What MAT adds to the streaming formats' growth: that variable, within 3 MiB (every
  // variable in memory at once would add about 75 MiB here).
  EXPECT_LT((lm.mib - sm.mib) - (l.mib - s.mib), variable_mib + 3.0)
      << "with mat: 2 s: " << sm.mib << " MiB, 40 s: " << lm.mib << " MiB; without: " << s.mib << ", " << l.mib
      << " MiB; the largest variable grew " << variable_mib << " MiB";
  fs::remove_all(dir);
}

TEST(ResultsCsv, EventRowsComeInPairsAndTheGridIsDecimal) {
  const fs::path out = temp_dir("csv_events");
  const auto r = cli({"run", kFig5, "--out", out.string(), "--t-final", "1", "--output-interval", "0.01", "-q"});
  ASSERT_EQ(r.rc, 0) << r.err;
  std::ifstream in(out / "signals.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("t,event,ref.yr[0],", 0), 0u) << line;
  int before = 0, after = 0;
  double last_before = -1;
  while (std::getline(in, line)) {
    const double t = std::strtod(line.c_str(), nullptr);
    const char kind = line[line.find(',') + 1];
    if (kind == '1') before++, last_before = t;
    if (kind == '2') {
      after++;
      EXPECT_EQ(t, last_before) << "the row after an event has its time";
    }
    if (kind == '0') {
      EXPECT_EQ(t, std::strtod(std::to_string(t).c_str(), nullptr)) << line.substr(0, 30);
    }
  }
  EXPECT_GE(before, 1);  // the disturbance switches on at t = 0.5
  EXPECT_EQ(before, after);
  fs::remove_all(out);
}

TEST(ResultsFolder, ANewRunRemovesWhatTheLastOneWroteAndNothingElse) {
  const fs::path out = temp_dir("folder_clear");
  fs::create_directories(out);
  std::ofstream(out / "signals.h5") << "old";
  std::ofstream(out / "old_plot.png") << "old";
  std::ofstream(out / "notes.txt") << "mine";
  std::ofstream(out / ".blocksim-manifest") << "signals.h5\nold_plot.png\n../../etc/passwd\n";
  const auto r = cli({"run", kFig5, "--out", out.string(), "--t-final", "0.1", "-q"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_FALSE(fs::exists(out / "signals.h5"));
  EXPECT_FALSE(fs::exists(out / "old_plot.png"));
  EXPECT_TRUE(fs::exists(out / "notes.txt")) << "a file blocksim did not write was removed";
  EXPECT_TRUE(fs::exists(out / "signals.csv"));
  EXPECT_EQ(slurp(out / "diagram.json"), slurp(kFig5)) << "diagram.json is the text loaded";
  fs::remove_all(out);
}

namespace {
// What `sha256sum FILE` prints first: the digest, from a tool that is not blocksim's.
std::string sha256sum(const fs::path& f) {
  const std::string cmd = "sha256sum '" + f.string() + "'";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return "";
  char buf[65] = {};
  const std::size_t n = std::fread(buf, 1, 64, p);
  ::pclose(p);
  return std::string(buf, n);
}
}  // namespace

TEST(ResultsFolder, RecordsTheFilesReadWithDigestsAndAFlattenedDiagramThatReproducesTheRun) {
  // A private copy of figure 5 and its controller subsystem (edited below).
  const fs::path dir = temp_dir("flat_record");
  fs::create_directories(dir / "subsystems");
  const fs::path src = fs::path(BLOCKSIM_SOURCE_DIR) / "diagrams";
  fs::copy_file(src / "fig5_nmpc_estimator49.json", dir / "fig5.json");
  fs::copy_file(src / "subsystems" / "nmpc_observer_estimator49.json",
                dir / "subsystems" / "nmpc_observer_estimator49.json");
  const fs::path sub = dir / "subsystems" / "nmpc_observer_estimator49.json";
  auto r = cli(
      {"run", (dir / "fig5.json").string(), "--out", (dir / "a").string(), "--t-final", "0.6", "--rtol", "1e-7", "-q"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto stats = nlohmann::json::parse(slurp(dir / "a" / "stats.json"));
  ASSERT_EQ(stats["sources"].size(), 2u) << stats.dump(2);
  EXPECT_EQ(stats["sources"][0]["role"], "diagram");
  EXPECT_EQ(stats["sources"][0]["sha256"], sha256sum(dir / "fig5.json"));
  EXPECT_EQ(stats["sources"][0]["bytes"], fs::file_size(dir / "fig5.json"));
  EXPECT_EQ(stats["sources"][1]["role"], "subsystem");
  EXPECT_EQ(fs::path(stats["sources"][1]["path"].get<std::string>()), fs::canonical(sub));
  EXPECT_EQ(stats["sources"][1]["sha256"], sha256sum(sub));
  // The flattened diagram holds the run's settings (command-line overrides included).
  const auto flat = nlohmann::json::parse(slurp(dir / "a" / "diagram.flat.json"));
  EXPECT_EQ(flat["simulation"]["t_final"], 0.6);
  EXPECT_EQ(flat["simulation"]["rtol"], 1e-7);
  EXPECT_EQ(flat["flattened"], stats["sources"]);
  // Edit the subsystem after the run: the flattened diagram still reproduces the run bit for
  // bit (it is what was loaded), while the edited original no longer does.
  std::string text = slurp(sub);
  const auto at = text.find("\"h1\": 10000.0");  // the observer's gain (not set by fig5.json)
  ASSERT_NE(at, std::string::npos);
  text.replace(at, std::string("\"h1\": 10000.0").size(), "\"h1\": 20000.0");
  std::ofstream(sub, std::ios::trunc) << text;
  r = cli({"run", (dir / "a" / "diagram.flat.json").string(), "--out", (dir / "b").string(), "-q"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_EQ(slurp(dir / "b" / "signals.csv"), slurp(dir / "a" / "signals.csv"));
  r = cli(
      {"run", (dir / "fig5.json").string(), "--out", (dir / "c").string(), "--t-final", "0.6", "--rtol", "1e-7", "-q"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(slurp(dir / "c" / "signals.csv"), slurp(dir / "a" / "signals.csv"));
  // A name with '/' is for flattened files only.
  std::ofstream(dir / "slash.json") << R"({"name": "s", "blocks": [{"name": "a/b", "type": "constant"}]})";
  r = cli({"check", (dir / "slash.json").string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("/blocks/0/name"), std::string::npos) << r.err;
  fs::remove_all(dir);
}

TEST(ResultsFolder, ASecondRunIntoAFolderInUseIsRefused) {
  const fs::path out = temp_dir("folder_lock");
  fs::create_directories(out);
  const int fd = ::open((out / ".blocksim.lock").c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX), 0);  // as a run in flight holds it
  const auto r = cli({"run", kFig5, "--out", out.string(), "--t-final", "0.1", "-q"});
  EXPECT_EQ(r.rc, kExitSimulationFailed);
  EXPECT_NE(r.err.find("in use by another blocksim run"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out / "stats.json"));
  ::close(fd);
  const auto again = cli({"run", kFig5, "--out", out.string(), "--t-final", "0.1", "-q"});
  EXPECT_EQ(again.rc, 0) << again.err;
  fs::remove_all(out);
}

TEST(ResultsFolder, StatsSayIncompleteUntilTheRunEnds) {
  const fs::path out = temp_dir("folder_stats");
  RunDescription desc;
  desc.diagram_name = "d";
  desc.diagram_file = "d.json";
  desc.diagram_text = "{}";
  desc.formats = {"csv"};
  {
    ResultsFolder folder(out, desc);
    const auto first = nlohmann::json::parse(slurp(out / "stats.json"));
    EXPECT_FALSE(first.at("complete").get<bool>());
    EXPECT_TRUE(first.at("running").get<bool>());
    SimulationResult r;
    r.complete = true;
    folder.finish(r);
  }
  const auto last = nlohmann::json::parse(slurp(out / "stats.json"));
  EXPECT_TRUE(last.at("complete").get<bool>());
  EXPECT_FALSE(last.contains("running"));
  fs::remove_all(out);
}

TEST(ResultsWriteFailure, AResultFileThatCannotBeCreatedIsAClearError) {
  const fs::path out = temp_dir("write_fail");
  // A folder where the CSV goes, left by an earlier run's manifest: removing it fails.
  fs::create_directories(out / "signals.csv" / "x");
  std::ofstream(out / ".blocksim-manifest") << "signals.csv\n";
  auto r = cli({"run", kFig5, "--out", out.string(), "--t-final", "0.1", "-q"});
  EXPECT_EQ(r.rc, kExitSimulationFailed);
  EXPECT_NE(r.err.find("cannot remove " + (out / "signals.csv").string()), std::string::npos) << r.err;
  // Without a manifest, the folder is not blocksim's to clear.
  fs::remove(out / ".blocksim-manifest");
  r = cli({"run", kFig5, "--out", out.string(), "--t-final", "0.1", "-q"});
  EXPECT_EQ(r.rc, kExitSimulationFailed);
  EXPECT_NE(r.err.find("holds signals.csv"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_directory(out / "signals.csv" / "x"));
  fs::remove_all(out);
}

TEST(ResultsWriteFailure, AFullDiskEndsTheRunMarkedIncompleteWithTheReason) {
  // A file-size limit (ulimit -f, SIGXFSZ ignored) makes write(2) fail with EFBIG mid-run,
  // as a full disk does with ENOSPC.
  const fs::path out = temp_dir("disk_full");
  const std::string cmd = "ulimit -f 2000; trap '' XFSZ; exec " + std::string(BLOCKSIM_EXE) + " run " + kFig5 +
                          " -q --out " + out.string() + " 2>" + (out.string() + ".err");
  const int status = std::system(("sh -c \"" + cmd + "\"").c_str());
  EXPECT_NE(status, 0);
  const std::string err = slurp(out.string() + ".err");
  EXPECT_NE(err.find("cannot write results"), std::string::npos) << err;
  const auto stats = nlohmann::json::parse(slurp(out / "stats.json"));
  EXPECT_FALSE(stats.at("complete").get<bool>());
  EXPECT_NE(stats.at("reason").get<std::string>().find("cannot write"), std::string::npos) << stats.dump();
  EXPECT_GT(fs::file_size(out / "signals.csv"), 100000u) << "the rows written before the failure are kept";
  fs::remove_all(out);
  fs::remove(out.string() + ".err");
}

TEST(Progress, ShownWithProgressAndNotOtherwiseWhenStderrIsNoTerminal) {
  const fs::path out = temp_dir("progress");
  const auto shown = cli({"run", kFig5, "--out", out.string(), "--t-final", "30", "--progress", "-q"});
  ASSERT_EQ(shown.rc, 0) << shown.err;
  EXPECT_NE(shown.err.find("\rt = "), std::string::npos) << shown.err;
  EXPECT_NE(shown.err.find(" / 30 s"), std::string::npos) << shown.err;
  EXPECT_NE(shown.err.find("steps "), std::string::npos);
  EXPECT_NE(shown.err.find("ETA "), std::string::npos);
  EXPECT_EQ(shown.err.back(), '\r') << "the line is cleared at the end";
  const auto hidden = cli({"run", kFig5, "--out", out.string(), "--t-final", "30", "-q"});
  ASSERT_EQ(hidden.rc, 0);
  EXPECT_EQ(hidden.err, "");
  fs::remove_all(out);
}

TEST(ResultsOptions, BadFormatsLogsAndDecimationAreBadInput) {
  const fs::path out = temp_dir("bad_options");
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  for (const auto& c :
       std::vector<Case>{{{"--format", "xlsx"}, "--format: unknown format \"xlsx\" (known: csv, hdf5, mat)"},
                         {{"--every", "0"}, "--every: expected a whole number from 1 to 1e9"},
                         {{"--every", "ten"}, "--every: expected a whole number"},
                         {{"--log", "plant.y:0"}, "--log plant.y:0: after the colon comes how often to log"},
                         {{"--log", "plant.nope"}, "--log: block \"plant\""},
                         {{"--compression", "zstd"}, "--compression: expected none, gzip or gzip:N"}}) {
    std::vector<std::string> args = {"run", kFig5, "--out", out.string()};
    args.insert(args.end(), c.args.begin(), c.args.end());
    const auto r = cli(args);
    EXPECT_EQ(r.rc, kExitBadInput) << c.args[0] << " " << c.args[1] << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }
  fs::remove_all(out);
}

TEST(WriterThread, RowsAndAFaultAreTheSameAsWhenTheSolverThreadEvaluates) {
  // g.y = 1e308 * t is logged but feeds no state: only recording evaluates it, and it
  // overflows past t = 1.797. Evaluated on the writer thread, the run must end with the
  // same message and keep the same rows, bit for bit, as when evaluated inline.
  BlockRegistry reg;
  register_standard_blocks(reg);
  const std::string text = R"({"name": "overflow",
    "blocks": [{"name": "one", "type": "constant", "params": {"value": [1.0]}},
               {"name": "clock", "type": "integrator"},
               {"name": "g", "type": "gain", "params": {"k": 1e308}}],
    "connections": [{"from": "one.y", "to": "clock.u"}, {"from": "clock.y", "to": "g.u"}],
    "log": ["clock.y", "g.y"],
    "simulation": {"t_final": 30, "output_interval": 0.001}})";
  // 30 000 rows are more blocks than the writer's pool holds: the solver must hand a block
  // over after the writer found the fault, and learns of it there.
  LoadedDiagram d = load_diagram_text(text, reg);
  const blocksim::testing::InlineAndThreaded r =
      blocksim::testing::run_inline_and_threaded(*d.diagram, d.spec.simulation);
  ASSERT_FALSE(r.inline_run.complete);
  EXPECT_NE(r.inline_run.failure.find("block \"g\" (gain) output \"y\"[0] is inf at t = 1.798"), std::string::npos)
      << r.inline_run.failure;
  blocksim::testing::expect_same_rows(r);
  EXPECT_GT(r.kept.times.size(), 1700u);
}

TEST(WriterThread, ValuesEqualInlineEvaluationOnTheShippedFigure5) {
  BlockRegistry reg;
  register_standard_blocks(reg);
  LoadedDiagram d = load_diagram(kFig5, reg);
  SimulationSettings s = d.spec.simulation;
  s.t_final = 1;  // events (saturation, the disturbance switching on) included
  const blocksim::testing::InlineAndThreaded r = blocksim::testing::run_inline_and_threaded(*d.diagram, s);
  ASSERT_TRUE(r.threaded.complete) << r.threaded.failure;
  EXPECT_GT(r.threaded.state_events + r.threaded.time_events, 0);
  blocksim::testing::expect_same_rows(r);
}

TEST(WriterThread, RowsTheSolverThreadEvaluatesWhenTheWriterIsBehindAreTheSame) {
  // share_after 0: the solver's thread evaluates every block before handing it over (what
  // it does when the writer is 16 blocks behind), with each row's modes and segment end
  // and its own put back after. Figure 5 with its events, and an overflow fault (g.y, the
  // overflow test's signal, its clock driven by 1 + sin(10 t) so that steps go on): rows,
  // values, the run's steps (it ends at the fault) and the message the same as inline.
  BlockRegistry reg;
  register_standard_blocks(reg);
  LoadedDiagram fig5 = load_diagram(kFig5, reg);
  SimulationSettings s = fig5.spec.simulation;
  s.t_final = 1;
  LoadedDiagram overflow = load_diagram_text(R"({"name": "overflow",
    "blocks": [{"name": "one", "type": "sine", "params": {"omega": [10.0], "bias": [1.0]}},
               {"name": "clock", "type": "integrator"},
               {"name": "g", "type": "gain", "params": {"k": 1e308}}],
    "connections": [{"from": "one.y", "to": "clock.u"}, {"from": "clock.y", "to": "g.u"}],
    "log": ["clock.y", "g.y"],
    "simulation": {"t_final": 30, "output_interval": 0.001}})",
                                             reg);
  for (const auto& [diagram, settings] :
       {std::pair{fig5.diagram.get(), s}, std::pair{overflow.diagram.get(), overflow.spec.simulation}}) {
    const blocksim::testing::InlineAndThreaded r = blocksim::testing::run_inline_and_threaded(*diagram, settings, 0);
    const SimulationResult& inline_run = r.inline_run;
    const SimulationResult& shared = r.threaded;
    const std::string name = diagram->name();
    EXPECT_EQ(r.rows_by_caller, inline_run.rows()) << name;
    blocksim::testing::expect_same_rows(r, name);
    if (inline_run.complete) {
      EXPECT_EQ(shared.stats.steps, inline_run.stats.steps) << name;
    } else {
      // Found at the hand-off of the block it is in, the fault ends the run there; found by
      // the writer, the solver learns of it at that hand-off at the soonest.
      SimulationResult ignored;
      MemorySink dropped(ignored);
      WriterThread plain(dropped);
      const SimulationResult later = simulate(*diagram, settings, plain);
      EXPECT_EQ(later.failure, inline_run.failure);
      EXPECT_LE(shared.stats.steps, later.stats.steps) << name;
    }
  }
}

TEST(WriterThread, TheSolverThreadEvaluatesOnlyWhenSixteenBlocksWaitOnABusyWriter) {
  // A writer that keeps pace on average is behind for a moment whenever it writes a
  // file's chunk; a block the solver evaluated then cost the solver what the writer would
  // have done anyway. So the solver's thread shares the work only when 16 blocks wait. Held
  // in its sink's write() (a gate), the writer is busy; the solver hands blocks over one by
  // one and evaluates none until 16 wait, then every one after.
  struct Gate final : ResultSink {
    std::mutex m;
    std::condition_variable cv;
    bool open = false;
    std::atomic<bool> entered{false};
    void begin(const LogLayout&) override {}
    void write(const RowBlock&) override {
      entered = true;
      std::unique_lock lock(m);
      cv.wait(lock, [&] { return open; });
    }
    void finish(const SimulationResult&) override {}
    void release() {
      {
        std::lock_guard lock(m);
        open = true;
      }
      cv.notify_all();
    }
  } gate;
  BlockRegistry reg;
  register_standard_blocks(reg);
  LoadedDiagram d = load_diagram(kFig5, reg);
  const CompiledDiagram& diagram = *d.diagram;
  RunContext solver(diagram);
  const std::vector<double> x(static_cast<std::size_t>(diagram.size()), 0.0);
  const std::vector<int> modes(static_cast<std::size_t>(std::max(diagram.num_modes(), 1)), 0);
  WriterThread writer(gate);
  // Rows go to the sink one at a time: the first row the writer evaluates holds it.
  StateBlock states = writer.begin_states(diagram, LogLayout::of(diagram), 1);
  long grid = 0;
  const auto hand_over = [&] {
    for (int r = 0; r < 4; ++r, ++grid) states.append(1e-3 * grid, grid, RowKind::sample, x.data(), modes.data(), 1.0);
    writer.write_states(states, &solver);
  };
  hand_over();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!gate.entered && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
  if (!gate.entered) {  // let the writer go before failing: its destructor joins it
    gate.release();
    FAIL() << "the writer never reached its sink's write()";
  }
  for (int waiting = 0; waiting < 16; ++waiting) {
    hand_over();
    EXPECT_EQ(writer.rows_evaluated_by_caller(), 0u) << "with " << waiting << " blocks waiting";
  }
  hand_over();  // 16 wait: this one is evaluated here
  EXPECT_EQ(writer.rows_evaluated_by_caller(), 4u);
  hand_over();
  EXPECT_EQ(writer.rows_evaluated_by_caller(), 8u);
  gate.release();
  writer.drain();
  EXPECT_EQ(writer.rows_written(), static_cast<std::size_t>(grid));
}

TEST(WriterThread, RowsReachTheSinkInFullBlocksThoughStatesComeInSmallOnes) {
  // The solver hands states over kStateRows at a time (so the writer keeps pace); the
  // inner sink still gets its rows a full block at a time (an HDF5 write per dataset and
  // call costs microseconds), with only the last block short.
  struct Counting final : ResultSink {
    std::vector<std::size_t> sizes;
    void begin(const LogLayout&) override {}
    void write(const RowBlock& rows) override { sizes.push_back(rows.size()); }
    void finish(const SimulationResult&) override {}
  } counting;
  BlockRegistry reg;
  register_standard_blocks(reg);
  LoadedDiagram d = load_diagram(kFig5, reg);
  SimulationSettings s = d.spec.simulation;
  s.t_final = 1;  // 10 k rows at the diagram's 1e-4 s
  const std::size_t cap = rows_per_block(d.diagram->logged_width());
  ASSERT_GT(cap, 4 * WriterThread::kStateRows);
  WriterThread writer(counting);
  const SimulationResult r = simulate(*d.diagram, s, writer);
  ASSERT_TRUE(r.complete) << r.failure;
  ASSERT_GE(counting.sizes.size(), 2u);
  std::size_t total = 0;
  for (std::size_t i = 0; i < counting.sizes.size(); ++i) {
    total += counting.sizes[i];
    if (i + 1 < counting.sizes.size()) {
      EXPECT_EQ(counting.sizes[i], cap) << "block " << i;
    }
  }
  EXPECT_EQ(total, r.rows());
}

TEST(WriterThread, AStateBlockHoldsItsCapacityAndRefusesMore) {
  // Appending writes in place into arrays allocated at full capacity: a row beyond it is
  // refused, not written past the end; clear() makes room again.
  const double x[3] = {1, 2, 3};
  const int modes[2] = {-1, 1};
  StateBlock b(3, 2, 4);
  for (int i = 0; i < 4; ++i) b.append(0.1 * i, i, RowKind::sample, x, modes, 5.0);
  ASSERT_TRUE(b.full());
  EXPECT_EQ(b.size(), 4u);
  EXPECT_THROW(b.append(0.4, 4, RowKind::sample, x, modes, 5.0), std::length_error);
  EXPECT_EQ(b.size(), 4u);
  EXPECT_EQ(b.t(3), 0.1 * 3);
  EXPECT_EQ(b.x(3)[2], 3.0);
  EXPECT_EQ(b.modes(3)[0], -1);
  b.clear();
  EXPECT_TRUE(b.empty());
  b.append(1.0, -1, RowKind::after_event, x, modes, 5.0);
  EXPECT_EQ(b.kind(0), RowKind::after_event);
  EXPECT_EQ(b.grid(0), -1);
}
