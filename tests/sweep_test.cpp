// Sweeps: metrics against closed forms, the runs a spec makes, determinism across --jobs,
// shards and merges, failures as rows, interruption and --resume, and the spec's errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sched.h>

#include <cmath>
#include <cstdlib>
#include <numbers>

#include "cli_support.hpp"
#include "framework/sweep/metrics.hpp"
#include "framework/sweep/random_stream.hpp"
#include "framework/sweep/sweep_runner.hpp"
#include "test_support.hpp"

namespace blocksim {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using testing::cli;
using ::testing::HasSubstr;
using testing::slurp;

// wave = A sin(2 pi t) (A = 2), decay' = -decay from 1 (decay = e^-t), level = a constant;
// 0 to 6 s logged every 1 ms.
json signals_diagram(double output_interval = 1e-3) {
  json d = json::parse(R"({
    "blocksim": 1, "name": "metrics_test",
    "blocks": [
      {"name": "wave", "type": "sine", "params": {"amplitude": 2.0, "omega": 6.283185307179586}},
      {"name": "zero", "type": "constant", "params": {"value": 0.0}},
      {"name": "decay", "type": "state_space", "params": {"A": [[-1]], "B": [[0]], "C": [[1]], "x0": [1]}},
      {"name": "level", "type": "constant", "params": {"value": [1.0, 2.0]}}
    ],
    "connections": [{"from": "zero.y", "to": "decay.u"}],
    "simulation": {"t_start": 0, "t_final": 6, "solver": "bdf", "rtol": 1e-10, "atol": 1e-12, "output_interval": 0.001},
    "log": ["wave.y", "decay.y", "level.y"]
  })");
  d["simulation"]["output_interval"] = output_interval;
  return d;
}

std::vector<double> metrics_of(const json& diagram, const std::vector<MetricSpec>& metrics) {
  LoadedDiagram d = testing::load_text(diagram.dump());
  MetricsSink sink(metrics);
  const SimulationResult r = simulate(*d.diagram, d.spec.simulation, sink);
  EXPECT_TRUE(r.complete) << r.failure;
  return sink.values();
}

MetricSpec metric(MetricKind k, const std::string& signal, double from = -INFINITY, double to = INFINITY) {
  MetricSpec m;
  m.name = "m";
  m.kind = k;
  m.signal = signal;
  m.from = from;
  m.to = to;
  return m;
}

TEST(SweepMetrics, MatchTheClosedFormsOfASineAndAnExponential) {
  const double A = 2.0, h = 1e-3, pi = std::numbers::pi;
  std::vector<MetricSpec> ms = {metric(MetricKind::max_abs, "wave.y[0]"),
                                metric(MetricKind::rms, "wave.y[0]"),
                                metric(MetricKind::mean, "wave.y[0]"),
                                metric(MetricKind::final_value, "wave.y[0]"),
                                metric(MetricKind::max, "decay.y[0]"),
                                metric(MetricKind::min, "decay.y[0]"),
                                metric(MetricKind::max_abs, "wave.y[0]", 0.3, 0.4)};
  MetricSpec at = metric(MetricKind::at, "wave.y[0]");
  at.time = 0.3;  // on the grid
  ms.push_back(at);
  at.time = 0.3005;  // between two rows: linear interpolation
  ms.push_back(at);
  MetricSpec settle = metric(MetricKind::settling_time, "decay.y[0]");
  settle.band = 0.01;  // e^-t <= 0.01 from t = ln 100 on
  ms.push_back(settle);
  MetricSpec never = metric(MetricKind::settling_time, "wave.y[0]", 0.0, 5.75);  // ends at a peak
  never.band = 0.5 * A;  // the sine leaves the band every period
  ms.push_back(never);
  const auto v = metrics_of(signals_diagram(), ms);
  ASSERT_EQ(v.size(), ms.size());
  EXPECT_NEAR(v[0], A, A * (1 - std::cos(2 * pi * h / 2)) + 1e-12);  // the peak is at most h/2 from a row
  EXPECT_NEAR(v[1], A / std::sqrt(2.0), 1e-6);                       // whole periods
  EXPECT_NEAR(v[2], 0.0, 1e-6);
  EXPECT_NEAR(v[3], A * std::sin(2 * pi * 6.0), 1e-9);
  EXPECT_NEAR(v[4], 1.0, 1e-12);
  EXPECT_NEAR(v[5], std::exp(-6.0), 1e-8);
  EXPECT_NEAR(v[6], A * std::sin(2 * pi * 0.3), 1e-9);  // sin is largest in [0.3, 0.4] at 0.3 (decreasing from 0.25)
  EXPECT_NEAR(v[7], A * std::sin(2 * pi * 0.3), 1e-9);
  EXPECT_NEAR(v[8], A * std::sin(2 * pi * 0.3005), A * std::pow(2 * pi, 2) * h * h / 8);
  EXPECT_NE(v[8], A * std::sin(2 * pi * 0.3));
  EXPECT_GE(v[9], std::log(100.0) - 1e-6);
  EXPECT_LE(v[9], std::log(100.0) + h + 1e-6);
  EXPECT_TRUE(std::isinf(v[10]) && v[10] > 0);
}

TEST(SweepMetrics, AWholePortGivesAColumnPerElementAndAMissingSignalIsNamed) {
  const std::vector<std::string> cols = {"level.y[0]", "level.y[1]", "wave.y[0]"};
  std::vector<MetricSpec> ms = {metric(MetricKind::final_value, "level.y"),
                                metric(MetricKind::final_value, "wave.y[0]")};
  ms[0].name = "lv";
  ms[1].name = "w";
  EXPECT_EQ(metric_columns(ms, cols), (std::vector<std::string>{"lv[0]", "lv[1]", "w"}));
  const auto v = metrics_of(signals_diagram(), ms);
  EXPECT_EQ(v, (std::vector<double>{1.0, 2.0, v[2]}));
  ms[1].signal = "wave.y[3]";
  ms[1].where = "/metrics/1";
  testing::expect_input_error([&] { metric_columns(ms, cols); }, {"metric \"w\"", "/metrics/1", "wave.y[3]"});
}

TEST(SweepSpecs, GridIsANestedProductAndAnAxisCanSetSeveralParametersAffinely) {
  Diagnostics d;
  const SweepSpec s = parse_sweep_spec(json::parse(R"({
    "grid": [{"name": "a", "param": "x.v", "values": [1, 2, 3]},
             {"name": "b", "values": {"from": 0, "to": 1, "num": 3},
              "set": {"y.v": {"offset": 5, "scale": 2}, "z.v": {"scale": -1}}}]})"),
                                       "spec.json", d);
  ASSERT_TRUE(d.empty()) << d.to_string("spec.json");
  ASSERT_EQ(s.total_runs(), 9);
  EXPECT_EQ(s.values(0), (std::vector<double>{1, 0}));
  EXPECT_EQ(s.values(1), (std::vector<double>{1, 0.5}));
  EXPECT_EQ(s.values(5), (std::vector<double>{2, 1}));  // the last axis varies fastest
  EXPECT_EQ(s.values(6), (std::vector<double>{3, 0}));
  const auto o = s.overrides(5);
  ASSERT_EQ(o.size(), 3u);
  EXPECT_EQ(o[0].name, "x.v");
  EXPECT_EQ(o[0].value, 2.0);
  EXPECT_EQ(o[1].name, "y.v");
  EXPECT_EQ(o[1].value, 7.0);
  EXPECT_EQ(o[2].name, "z.v");
  EXPECT_EQ(o[2].value, -1.0);
}

TEST(SweepSpecs, ARunsRandomValuesDependOnlyOnSeedRunAndAxis) {
  SweepSpec s;
  s.random = {parse_random_option("u=uniform:2:5"), parse_random_option("n=normal:1:0.5")};
  s.samples = 4000;
  s.seed = 7;
  double sum = 0, sum2 = 0;
  for (long i = 0; i < s.total_runs(); ++i) {
    const auto v = s.values(i);
    EXPECT_GE(v[0], 2.0);
    EXPECT_LT(v[0], 5.0);
    sum += v[1];
    sum2 += v[1] * v[1];
  }
  const double n = static_cast<double>(s.total_runs()), mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 1.0, 4 * 0.5 / std::sqrt(n));  // 4 standard errors
  EXPECT_NEAR(sd, 0.5, 0.05);
  SweepSpec fewer = s;
  fewer.samples = 10;  // run i's values do not depend on how many runs there are
  EXPECT_EQ(fewer.values(9), s.values(9));
  SweepSpec other = s;
  other.seed = 8;
  EXPECT_NE(other.values(9), s.values(9));
  EXPECT_NE(RandomStream(7, 9, 0).next(), RandomStream(7, 9, 1).next());
}

TEST(SweepSpecs, ProblemsAreReportedAtTheirJsonPaths) {
  Diagnostics d;
  parse_sweep_spec(json::parse(R"({"gird": {}, "grid": {"x.v": {"from": 0, "to": 1}},
    "random": [{"param": "y.v"}], "metrics": [{"name": "m", "kind": "maximum", "signal": "a.b"}], "samples": 0})"),
                   "spec.json", d);
  const std::string text = d.to_string("spec.json");
  EXPECT_TRUE(testing::has_problem(d, "/gird", "unknown")) << text;
  EXPECT_TRUE(testing::has_problem(d, "/grid/x.v/num", "a range needs")) << text;
  EXPECT_TRUE(testing::has_problem(d, "/random/0", "needs its distribution")) << text;
  EXPECT_TRUE(testing::has_problem(d, "/metrics/0/kind", "max_abs")) << text;
  EXPECT_TRUE(testing::has_problem(d, "/samples", "whole number")) << text;
  Diagnostics d2;
  SweepSpec s;
  s.random = {parse_random_option("u=uniform:0:1")};
  check_sweep_spec(s, d2);
  EXPECT_TRUE(testing::has_problem(d2, "/samples", "random axes need")) << d2.to_string("x");
  testing::expect_input_error([] { parse_grid_option("x.v=1,two"); }, {"--grid x.v=1,two", "mix numbers and texts"});
  testing::expect_input_error([] { parse_grid_option("x.v=1,inf"); },
                              {"--grid x.v=1,inf", "mix numbers and texts (\"inf\" is not a finite number, \"1\" is)"});
  // Axis arithmetic that overflows: a range wider than a double, an affine target to inf.
  Diagnostics d3;
  parse_sweep_spec(
      json::parse(R"({"grid": [{"name": "w", "param": "x.v", "values": {"from": -1e308, "to": 1e308, "num": 3}}],
    "metrics": [{"name": "m", "kind": "max_abs", "signal": "a.b"}]})"),
      "spec.json", d3);
  EXPECT_TRUE(testing::has_problem(d3, "/grid/0/values", "wider than a double holds")) << d3.to_string("x");
  Diagnostics d4;
  const SweepSpec big = parse_sweep_spec(json::parse(R"({"grid": [{"name": "w", "values": [1, 10],
    "set": {"x.v": {"offset": 0, "scale": 1e308}}}], "metrics": [{"name": "m", "kind": "max_abs", "signal": "a.b"}]})"),
                                         "spec.json", d4);
  ASSERT_TRUE(d4.empty()) << d4.to_string("x");
  check_sweep_spec(big, d4);
  EXPECT_TRUE(testing::has_problem(d4, "/grid/0", "which is not a finite number")) << d4.to_string("x");
  testing::expect_input_error([] { parse_random_option("x.v=gauss:0:1"); }, {"--random", "uniform"});
  testing::expect_input_error([] { parse_shard("2/2"); }, {"--shard 2/2", "0 .. N-1"});
}

// A sweep of the test diagram written to `dir`: its path.
fs::path write_case(const fs::path& dir, const json& spec) {
  fs::create_directories(dir);
  std::ofstream(dir / "d.json") << signals_diagram(0.01).dump(2);
  json s = spec;
  s["diagram"] = "d.json";
  std::ofstream(dir / "spec.json") << s.dump(2);
  return dir / "spec.json";
}

const json kSpec = json::parse(R"({
  "grid": [{"name": "amp", "param": "wave.amplitude", "values": [1, 2, 3]}],
  "random": {"wave.bias": {"normal": [0, 1]}},
  "samples": 4, "seed": 11,
  "metrics": [{"name": "peak", "kind": "max_abs", "signal": "wave.y[0]"},
              {"name": "lv", "kind": "final", "signal": "level.y"},
              {"name": "fin", "kind": "final", "signal": "wave.y[0]"}]})");

TEST(Sweeps, SummaryIsTheSameBytesWithOneOrTwoJobsAndFromMergedShards) {
  const fs::path dir = testing::temp_dir("sweep_same");
  const fs::path spec = write_case(dir, kSpec);
  const std::string sp = spec.string(), o = (dir / "out").string();
  auto one = cli({"sweep", "--spec", sp, "--jobs", "1", "-o", (dir / "j1").string(), "-q"});
  ASSERT_EQ(one.rc, 0) << one.err;
  auto two = cli({"sweep", "--spec", sp, "--jobs", "2", "-o", (dir / "j2").string(), "-q"});
  ASSERT_EQ(two.rc, 0) << two.err;
  for (int k = 0; k < 3; ++k) {
    auto r = cli({"sweep", "--spec", sp, "--shard", std::to_string(k) + "/3", "-o",
                  (dir / ("s" + std::to_string(k))).string(), "-q"});
    ASSERT_EQ(r.rc, 0) << r.err;
  }
  auto m = cli({"sweep-merge", (dir / "s2").string(), (dir / "s0").string(), (dir / "s1").string(), "-o", o});
  ASSERT_EQ(m.rc, 0) << m.err;
  const std::string a = slurp(dir / "j1" / "summary.csv");
  EXPECT_EQ(a, slurp(dir / "j2" / "summary.csv"));
  EXPECT_EQ(a, slurp(dir / "out" / "summary.csv"));
  EXPECT_NE(a, slurp(dir / "s1" / "summary.csv"));  // a shard holds a third of the rows

  // What the rows say: 12 runs, amp varies slowest, the metrics follow the values.
  const SummaryTable t = read_summary_table(dir / "j1" / "summary.csv");
  ASSERT_EQ(t.rows.size(), 12u);
  const int amp = t.column("amp"), bias = t.column("wave.bias"), peak = t.column("peak"), lv0 = t.column("lv[0]"),
            lv1 = t.column("lv[1]"), fin = t.column("fin");
  ASSERT_TRUE(amp > 0 && bias > 0 && peak > 0 && lv0 > 0 && lv1 > 0 && fin > 0);
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    const auto& r = t.rows[i];
    EXPECT_EQ(r[0], std::to_string(i));
    EXPECT_EQ(std::stod(r[amp]), 1.0 + static_cast<double>(i / 4));
    EXPECT_NEAR(std::stod(r[peak]), std::stod(r[amp]) + std::abs(std::stod(r[bias])), 1e-3 * std::stod(r[amp]));
    EXPECT_NEAR(std::stod(r[fin]), std::stod(r[bias]), 1e-9);  // A sin(2 pi 6) + bias
    EXPECT_EQ(r[lv0], "1");
    EXPECT_EQ(r[lv1], "2");
  }
  EXPECT_NE(t.rows[0][bias], t.rows[1][bias]);
  const json info = json::parse(slurp(dir / "out" / "sweep.json"));
  EXPECT_TRUE(info["complete"].get<bool>());
  EXPECT_EQ(info["runs_total"], 12);
  EXPECT_EQ(info["merged_from"].size(), 3u);
}

// --jobs defaults to the CPUs the process may use: its affinity mask (a Slurm job's, a
// taskset's), and no more than a Slurm task's SLURM_CPUS_PER_TASK.
TEST(Sweeps, JobsDefaultToTheCpusTheProcessMayUse) {
  const fs::path dir = testing::temp_dir("sweep_jobs");
  const std::string sp = write_case(dir, kSpec).string();
  auto jobs = [&](const std::string& name) {
    auto r = cli({"sweep", "--spec", sp, "-o", (dir / name).string(), "-q"});
    EXPECT_EQ(r.rc, 0) << r.err;
    return json::parse(slurp(dir / name / "sweep.json"))["jobs"].get<int>();
  };
  cpu_set_t all, one;
  ASSERT_EQ(sched_getaffinity(0, sizeof all, &all), 0);
  EXPECT_EQ(jobs("all"), CPU_COUNT(&all));
  CPU_ZERO(&one);
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &all)) {
      CPU_SET(c, &one);
      break;
    }
  ASSERT_EQ(sched_setaffinity(0, sizeof one, &one), 0);
  const int pinned = jobs("pinned");
  ASSERT_EQ(sched_setaffinity(0, sizeof all, &all), 0);
  EXPECT_EQ(pinned, 1);
  if (CPU_COUNT(&all) > 1) {
    ::setenv("SLURM_CPUS_PER_TASK", "1", 1);
    const int slurm = jobs("slurm");
    ::unsetenv("SLURM_CPUS_PER_TASK");
    EXPECT_EQ(slurm, 1);
  }
}

// --metric gives a command-line sweep the spec's metrics: the same columns and values as
// the spec with them, its mistakes named at the option.
TEST(Sweeps, MetricsFromTheCommandLineAreTheSpecsMetrics) {
  const fs::path dir = testing::temp_dir("sweep_metric_option");
  const std::string spec = write_case(dir, json::parse(R"({
    "grid": {"wave.amplitude": [1, 3]},
    "metrics": [{"name": "peak", "kind": "max_abs", "signal": "wave.y[0]", "window": [0.3, 0.5]},
                {"name": "d1", "kind": "at", "signal": "decay.y[0]", "time": 1}]})"))
                               .string();
  auto a = cli({"sweep", "--spec", spec, "-o", (dir / "a").string(), "-q"});
  ASSERT_EQ(a.rc, 0) << a.err;
  const std::string d = (dir / "d.json").string();
  auto b = cli({"sweep", d, "--grid", "wave.amplitude=1,3", "--metric", "peak=max_abs:wave.y[0],window=0.3:0.5",
                "--metric", "d1=at:decay.y[0],time=1", "-o", (dir / "b").string(), "-q"});
  ASSERT_EQ(b.rc, 0) << b.err;
  EXPECT_EQ(slurp(dir / "a" / "summary.csv"), slurp(dir / "b" / "summary.csv"));
  const SummaryTable t = read_summary_table(dir / "b" / "summary.csv");
  ASSERT_EQ(t.rows.size(), 2u);
  // On [0.3, 0.5] the largest |3 sin(2 pi t)| is at 0.3 (a row).
  EXPECT_NEAR(std::stod(t.rows[1][t.column("peak")]), 3 * std::sin(0.6 * std::numbers::pi), 1e-6);
  EXPECT_NEAR(std::stod(t.rows[1][t.column("d1")]), std::exp(-1.0), 1e-8);
  for (const auto& [arg, message] : std::vector<std::pair<std::string, std::string>>{
           {"e=maxabs:wave.y[0]", "--metric e=maxabs:wave.y[0]/kind: expected one of max_abs"},
           {"e=at:wave.y[0]", "--metric e=at:wave.y[0]: a metric of kind \"at\" needs \"time\""},
           {"e=max:wave.y[0],windw=0:1", "unknown metric key \"windw\" (did you mean \"window\"?)"},
           {"e=max:wave.y[0],window=1", "--metric e=max:wave.y[0],window=1: a window is window=FROM:TO"},
           {"e=max:wave.yy", "metric \"e\": the diagram has no signal \"wave.yy\""},
           {"e=max", "--metric e=max: expected NAME=KIND:SIGNAL"}}) {
    auto r = cli({"sweep", d, "--grid", "wave.amplitude=1", "--metric", arg, "-o", (dir / "c").string(), "-q"});
    EXPECT_EQ(r.rc, 2) << arg;
    EXPECT_THAT(r.err, HasSubstr(message)) << arg;
  }
}

// A text axis: each run's parameter gets the text as written (the solver's steps say which
// one ran), the summary and the plots show the texts, and a value the diagram refuses is a
// failed row. The label with a quote and a comma checks the CSV quoting and the gnuplot
// escaping of tic labels.
TEST(Sweeps, ATextAxisSetsEachRunsValueAsItIsAndLabelsItsPlot) {
  const fs::path dir = testing::temp_dir("sweep_text_axis");
  const std::string odd = "it's \"odd\", really";
  json spec = json::parse(R"({
    "grid": [{"name": "solver", "param": "simulation.solver", "values": ["bdf", "adams"]},
             {"name": "amp", "param": "wave.amplitude", "values": [1, 2]}],
    "metrics": [{"name": "peak", "kind": "max_abs", "signal": "wave.y[0]"}]})");
  spec["grid"][0]["values"].push_back(odd);
  auto r = cli({"sweep", "--spec", write_case(dir, spec).string(), "-o", (dir / "o").string(), "--plot", "-q"});
  ASSERT_EQ(r.rc, 0) << r.err;  // a sweep whose runs fail still succeeds: the rows say why
  const SummaryTable t = read_summary_table(dir / "o" / "summary.csv");
  ASSERT_EQ(t.rows.size(), 6u);
  const int solver = t.column("solver"), steps = t.column("steps"), success = t.column("success");
  for (std::size_t i = 0; i < 6; ++i)
    EXPECT_EQ(t.rows[i][static_cast<std::size_t>(solver)], (std::vector<std::string>{"bdf", "adams", odd})[i / 2]);
  EXPECT_THAT(slurp(dir / "o" / "summary.csv"), HasSubstr(",\"it's \"\"odd\"\", really\",")) << "RFC 4180 quoting";
  EXPECT_EQ(t.rows[4][static_cast<std::size_t>(success)], "0");
  EXPECT_THAT(t.rows[4][t.column("failure")], HasSubstr("simulation.solver"));
  // Each run's own solver, as `--set` gives it to one run.
  for (const std::string method : {"bdf", "adams"}) {
    auto one = cli({"sweep", (dir / "d.json").string(), "--grid", "wave.amplitude=2", "--set",
                    "simulation.solver=" + method, "-o", (dir / method).string(), "-q"});
    ASSERT_EQ(one.rc, 0) << one.err;
    const SummaryTable u = read_summary_table(dir / method / "summary.csv");
    EXPECT_EQ(u.rows[0][u.column("steps")], t.rows[method == "bdf" ? 1 : 3][static_cast<std::size_t>(steps)]);
  }
  EXPECT_NE(t.rows[1][static_cast<std::size_t>(steps)], t.rows[3][static_cast<std::size_t>(steps)]);
  // The plot against the text axis: its texts at the tics, escaped for gnuplot; gnuplot drew it.
  const std::string gp = slurp(dir / "o" / "plots" / "sweep_plots.gp");
  EXPECT_THAT(gp, HasSubstr("set xtics ('bdf' 0, 'adams' 1, 'it''s \"odd\", really' 2)"));
  EXPECT_EQ(slurp(dir / "o" / "plots" / "sweep_peak_vs_solver.png").substr(0, 4), "\x89PNG");
  EXPECT_EQ(slurp(dir / "o" / "plots" / "sweep_peak_vs_amp.png").substr(0, 4), "\x89PNG");
  EXPECT_THAT(gp, HasSubstr("title 'solver = it''s \"odd\", really'"));  // the legend of the other plot

  // The command line's form makes the same summary.
  auto c = cli({"sweep", (dir / "d.json").string(), "--grid", "solver=bdf,adams", "--grid", "amp=1,2", "-q", "-o",
                (dir / "c").string(), "--metric", "peak=max_abs:wave.y[0]"});
  EXPECT_EQ(c.rc, kExitBadInput);  // "solver" is no parameter: --grid names what it sets
  c = cli({"sweep", (dir / "d.json").string(), "--grid", "simulation.solver=bdf,adams", "--grid", "wave.amplitude=1,2",
           "-q", "-o", (dir / "c").string(), "--metric", "peak=max_abs:wave.y[0]"});
  ASSERT_EQ(c.rc, 0) << c.err;
  const SummaryTable ct = read_summary_table(dir / "c" / "summary.csv");
  for (std::size_t i = 0; i < 4; ++i)
    for (const char* col : {"steps", "peak"})
      EXPECT_EQ(ct.rows[i][ct.column(col)], t.rows[i][t.column(col)]) << i << " " << col;

  // What a text axis cannot be.
  for (const auto& [values, message] : std::vector<std::pair<std::string, std::string>>{
           {R"(["bdf", 1])", "/grid/0/values/1: expected a non-empty text like the axis's first value \"bdf\""},
           {R"([1, "bdf"])", "/grid/0/values/1: expected a finite number, got \"bdf\" (an axis lists numbers or"},
           {R"(["bdf", "bdf"])", "/grid/0/values/1: the value \"bdf\" is listed twice"},
           {R"(["bdf", ""])", "/grid/0/values/1: expected a non-empty text"}}) {
    json bad = json::parse(R"({"grid": [{"param": "simulation.solver"}],
                              "metrics": [{"name": "peak", "kind": "max_abs", "signal": "wave.y[0]"}]})");
    bad["grid"][0]["values"] = json::parse(values);
    auto b = cli({"sweep", "--spec", write_case(dir, bad).string(), "-o", (dir / "b").string(), "-q"});
    EXPECT_EQ(b.rc, kExitBadInput) << values;
    EXPECT_THAT(b.err, HasSubstr(message)) << values;
  }
  json scaled = json::parse(R"({"grid": [{"name": "s", "values": ["bdf", "adams"],
                                          "set": {"simulation.solver": {"scale": 2}}}]})");
  auto b = cli({"sweep", "--spec", write_case(dir, scaled).string(), "-o", (dir / "b").string(), "-q"});
  EXPECT_EQ(b.rc, kExitBadInput);
  EXPECT_THAT(b.err, HasSubstr("axis \"s\" lists texts, which set simulation.solver as they are: an offset and a "
                               "scale are for numbers"));
  b = cli({"sweep", (dir / "d.json").string(), "--grid", "simulation.solver=bdf,1", "-o", (dir / "b").string(), "-q"});
  EXPECT_EQ(b.rc, kExitBadInput);
  EXPECT_THAT(b.err, HasSubstr("--grid simulation.solver=bdf,1: the values mix numbers and texts"));
  b = cli({"sweep", (dir / "d.json").string(), "--grid", "wave.amplitude=0:1", "-o", (dir / "b").string(), "-q"});
  EXPECT_THAT(b.err, HasSubstr("a range is FROM:TO:NUM"));
  fs::remove_all(dir);
}

TEST(Sweeps, MergeRefusesMissingOrForeignShards) {
  const fs::path dir = testing::temp_dir("sweep_merge_bad");
  const fs::path spec = write_case(dir, kSpec);
  for (int k = 0; k < 2; ++k)
    ASSERT_EQ(cli({"sweep", "--spec", spec.string(), "--shard", std::to_string(k) + "/3", "-o",
                   (dir / ("s" + std::to_string(k))).string(), "-q"})
                  .rc,
              0);
  auto r = cli({"sweep-merge", (dir / "s0").string(), (dir / "s1").string(), "-o", (dir / "m").string()});
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("missing: 2"));
  ASSERT_EQ(
      cli({"sweep", "--spec", spec.string(), "--seed", "12", "--shard", "2/3", "-o", (dir / "s2").string(), "-q"}).rc,
      0);
  r = cli(
      {"sweep-merge", (dir / "s0").string(), (dir / "s1").string(), (dir / "s2").string(), "-o", (dir / "m").string()});
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("another sweep"));
}

TEST(Sweeps, TwoAxesOnOneParameterAndCollidingColumnsAreRefusedBeforeAnyRun) {
  const fs::path dir = testing::temp_dir("sweep_collide");
  // Two axes setting wave.amplitude: the second would overwrite the first in every run.
  fs::path spec = write_case(dir, json::parse(R"({
    "grid": [{"name": "a1", "param": "wave.amplitude", "values": [1, 2]},
             {"name": "a2", "param": "wave.amplitude", "values": [3, 4]}],
    "metrics": [{"name": "peak", "kind": "max_abs", "signal": "wave.y[0]"}]})"));
  auto r = cli({"sweep", "--spec", spec.string(), "-o", (dir / "o1").string(), "-q"});
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("/grid/1: axis \"a2\" sets wave.amplitude, which axis \"a1\" sets already")) << r.err;
  // level.y is two wide: metric "lv" makes lv[0] and lv[1], and another metric is "lv[1]".
  spec = write_case(dir, json::parse(R"({
    "grid": [{"name": "amp", "param": "wave.amplitude", "values": [1, 2]}],
    "metrics": [{"name": "lv", "kind": "final", "signal": "level.y"},
                {"name": "lv[1]", "kind": "final", "signal": "wave.y[0]"}]})"));
  r = cli({"sweep", "--spec", spec.string(), "-o", (dir / "o2").string(), "-q"});
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("two columns \"lv[1]\"")) << r.err;
  EXPECT_FALSE(fs::exists(dir / "o2" / "summary.csv")) << "a run started before the columns were checked";
  fs::remove_all(dir);
}

TEST(Sweeps, AFailedRunIsARowWithItsReasonAndTheOthersGoOn) {
  const fs::path dir = testing::temp_dir("sweep_fail");
  // A negative max_steps is refused by the diagram's checks; 20 steps are too few.
  const fs::path spec = write_case(dir, json::parse(R"({
    "grid": {"simulation.max_steps": [-1, 20, 100000]},
    "metrics": [{"name": "peak", "kind": "max_abs", "signal": "wave.y[0]"}]})"));
  auto r = cli({"sweep", "--spec", spec.string(), "-o", (dir / "o").string(), "-q"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const SummaryTable t = read_summary_table(dir / "o" / "summary.csv");
  ASSERT_EQ(t.rows.size(), 3u);
  const int ok = t.column("success"), why = t.column("failure"), peak = t.column("peak"), steps = t.column("steps");
  EXPECT_EQ(t.rows[0][ok], "0");
  EXPECT_THAT(t.rows[0][why], HasSubstr("bad input: "));
  EXPECT_THAT(t.rows[0][why], HasSubstr("max_steps"));
  EXPECT_EQ(t.rows[0][steps], "");
  EXPECT_EQ(t.rows[1][ok], "0");
  EXPECT_THAT(t.rows[1][why], HasSubstr("steps"));
  EXPECT_EQ(t.rows[1][peak], "");  // a failed run has no metrics
  EXPECT_EQ(t.rows[2][ok], "1");
  EXPECT_EQ(t.rows[2][why], "");
  EXPECT_NEAR(std::stod(t.rows[2][peak]), 2.0, 1e-3);

  // The plots mark the failed runs where they are, and the data says how many.
  r = cli({"sweep", "--spec", spec.string(), "-o", (dir / "p").string(), "-q", "--plot"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::string gp = slurp(dir / "p" / "plots" / "sweep_plots.gp");
  EXPECT_THAT(gp, HasSubstr("set label 'x 1 failed' at first -1, graph 0.06"));
  EXPECT_THAT(gp, HasSubstr("set label 'x 1 failed' at first 20, graph 0.06"));
  EXPECT_THAT(gp, Not(HasSubstr("at first 100000,")));
  EXPECT_THAT(gp, HasSubstr("2 failed run(s) marked"));
  EXPECT_EQ(slurp(dir / "p" / "plots" / "sweep_peak_vs_simulation_max_steps.csv"),
            "-1,,1\n20,,1\n100000," + t.rows[2][peak] + ",0\n");
}

TEST(Sweeps, AStoppedSweepKeepsItsFinishedRowsAndResumeCompletesTheSameSummary) {
  const fs::path dir = testing::temp_dir("sweep_resume");
  const fs::path spec_path = write_case(dir, kSpec);
  ASSERT_EQ(cli({"sweep", "--spec", spec_path.string(), "-o", (dir / "full").string(), "-q", "-j", "1"}).rc, 0);

  Diagnostics d;
  const SweepSpec spec = read_sweep_spec(spec_path.string(), d);
  ASSERT_TRUE(d.empty());
  StopSource stop;
  SweepOptions opt;
  opt.diagram = (dir / "d.json").string();
  opt.out = dir / "part";
  opt.jobs = 1;
  opt.stop = stop;
  opt.progress = [&](const SweepProgress& p) {
    if (p.done == 5) stop.request_stop();
  };
  const SweepOutcome o = run_sweep(spec, testing::registry(), opt);
  EXPECT_FALSE(o.complete);
  EXPECT_EQ(o.done, 5);
  EXPECT_FALSE(json::parse(slurp(dir / "part" / "sweep.json"))["complete"].get<bool>());
  const SummaryTable part = read_summary_table(dir / "part" / "summary.csv");
  EXPECT_EQ(part.rows.size(), 5u);

  auto r = cli({"sweep", "--spec", spec_path.string(), "-o", (dir / "part").string(), "--resume"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("5 kept from before"));
  EXPECT_EQ(slurp(dir / "part" / "summary.csv"), slurp(dir / "full" / "summary.csv"));

  // A killed process leaves a half-written last line: it is not a row.
  {
    std::string text = slurp(dir / "full" / "summary.csv");
    text.resize(text.size() - 10);
    std::ofstream(dir / "full" / "summary.csv", std::ios::binary) << text;
  }
  EXPECT_EQ(read_summary_table(dir / "full" / "summary.csv").rows.size(), 11u);
  // Another sweep into the same folder is not a resume.
  r = cli({"sweep", "--spec", spec_path.string(), "--seed", "3", "-o", (dir / "part").string(), "--resume"});
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("holds another sweep"));
}

TEST(Sweeps, BadNamesAndSignalsStopTheSweepBeforeAnyRun) {
  const fs::path dir = testing::temp_dir("sweep_names");
  fs::path spec = write_case(dir, json::parse(R"({"grid": {"wave.amplitud": [1, 2]}})"));
  auto r = cli({"sweep", "--spec", spec.string(), "-o", (dir / "o").string()});
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("amplitud"));
  EXPECT_THAT(r.err, HasSubstr("amplitude"));  // what exists there
  EXPECT_FALSE(fs::exists(dir / "o" / "summary.csv"));
  spec = write_case(dir, json::parse(R"({"grid": {"wave.amplitude": [1, 2]},
                                         "metrics": [{"name": "m", "kind": "final", "signal": "nothing.y"}]})"));
  r = cli({"sweep", "--spec", spec.string(), "-o", (dir / "o").string()});
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("metric \"m\""));
  EXPECT_THAT(r.err, HasSubstr("nothing.y"));
  r = cli({"sweep", (dir / "d.json").string(), "-o", (dir / "o").string()});
  EXPECT_EQ(r.rc, kExitBadInput);
  EXPECT_THAT(r.err, HasSubstr("no axis"));

  // Every problem of a spec at once, as for diagrams: a bad kind (the spec alone), a bad
  // signal and a bad axis (the diagram shows them), a duplicate name (the spec's checks).
  spec = write_case(dir, json::parse(R"({"grid": [{"name": "a", "param": "wave.amplitud", "values": [1]},
                                                  {"name": "b", "param": "wave.bias", "values": [0, 1]}],
    "metrics": [{"name": "k", "kind": "maxabs", "signal": "wave.y"},
                {"name": "s", "kind": "max", "signal": "wave.yy"},
                {"name": "b", "kind": "final", "signal": "wave.y"}]})"));
  r = cli({"sweep", "--spec", spec.string(), "-o", (dir / "o").string()});
  EXPECT_EQ(r.rc, kExitBadInput);
  const std::string at = spec.string() + ": ";
  EXPECT_THAT(r.err, HasSubstr(at + "/metrics/0/kind: expected one of"));
  EXPECT_THAT(r.err, HasSubstr(at + "/metrics/1: metric \"s\": the diagram has no signal \"wave.yy\""));
  EXPECT_THAT(r.err, HasSubstr(at + "/grid/0: axis \"a\": the diagram loads with none of"));
  EXPECT_THAT(r.err, HasSubstr("the column name \"b\" is used twice"));
  EXPECT_THAT(r.err, Not(HasSubstr("/grid/1:")));  // the good axis
  EXPECT_FALSE(fs::exists(dir / "o" / "summary.csv"));
}

TEST(Sweeps, KeepSignalsWritesEveryRunsFolderWithTheSameValues) {
  const fs::path dir = testing::temp_dir("sweep_keep");
  const fs::path spec = write_case(dir, json::parse(R"({"grid": {"wave.amplitude": [1, 3]}, "keep": "signals",
      "metrics": [{"name": "peak", "kind": "max_abs", "signal": "wave.y[0]"}]})"));
  auto r = cli({"sweep", "--spec", spec.string(), "-o", (dir / "o").string(), "-q", "--format", "csv,hdf5"});
  ASSERT_EQ(r.rc, 0) << r.err;
  for (int run = 0; run < 2; ++run) {
    const fs::path f = dir / "o" / "runs" / ("00000" + std::to_string(run));
    ASSERT_TRUE(fs::exists(f / "signals.csv")) << f;
    EXPECT_TRUE(fs::exists(f / "signals.h5"));
    EXPECT_TRUE(json::parse(slurp(f / "stats.json"))["complete"].get<bool>());
    // The peak of the kept CSV is the summary's metric.
    std::ifstream in(f / "signals.csv");
    std::string line;
    int col = -1;
    double peak = 0;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::stringstream ss(line);
      std::string cell;
      std::vector<std::string> cells;
      while (std::getline(ss, cell, ',')) cells.push_back(cell);
      if (col < 0) {
        col = static_cast<int>(std::find(cells.begin(), cells.end(), "wave.y[0]") - cells.begin());
        continue;
      }
      peak = std::max(peak, std::abs(std::stod(cells[static_cast<std::size_t>(col)])));
    }
    const SummaryTable t = read_summary_table(dir / "o" / "summary.csv");
    EXPECT_EQ(std::stod(t.rows[static_cast<std::size_t>(run)][t.column("peak")]), peak);
  }
}

TEST(Sweeps, ProgressLineAndPlotsOfMetricsAgainstAxesAndHistograms) {
  const fs::path dir = testing::temp_dir("sweep_plots");
  const fs::path spec = write_case(dir, kSpec);
  auto r = cli({"sweep", "--spec", spec.string(), "-o", (dir / "o").string(), "--plot", "--progress", "-j", "1"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("sweep: 12/12 runs, 0 failed,"));
  EXPECT_THAT(r.err, HasSubstr("runs/s"));
  EXPECT_THAT(r.out, HasSubstr("plots: 6 figure(s)"));  // 3 metrics x (1 grid axis + histograms)
  for (const char* f :
       {"sweep_peak_vs_amp.png", "sweep_lv_vs_amp.png", "sweep_fin_histogram.png", "sweep_lv_histogram.png"}) {
    const std::string png = slurp(dir / "o" / "plots" / f);
    EXPECT_EQ(png.substr(0, 4), "\x89PNG") << f;
  }
  // Tick labels with three significant digits, as the run plots have (gnuplot's default
  // %g-like format printed 0.000002 three times on one axis).
  EXPECT_THAT(slurp(dir / "o" / "plots" / "sweep_plots.gp"), HasSubstr("set format y '%.3g'"));
  // The data behind "peak against amp": the largest peak over the samples at each amplitude
  // (peaks are positive: the largest in magnitude).
  const SummaryTable t = read_summary_table(dir / "o" / "summary.csv");
  std::vector<double> worst(3, 0.0);
  for (const auto& row : t.rows)
    worst[static_cast<std::size_t>(std::stod(row[t.column("amp")]) - 1)] = std::max(
        worst[static_cast<std::size_t>(std::stod(row[t.column("amp")]) - 1)], std::stod(row[t.column("peak")]));
  std::istringstream data(slurp(dir / "o" / "plots" / "sweep_peak_vs_amp.csv"));
  std::string line;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(std::getline(data, line));
    EXPECT_NEAR(std::stod(line.substr(line.find(',') + 1)), worst[static_cast<std::size_t>(i)],
                1e-12 * worst[static_cast<std::size_t>(i)]);
  }
  // A signed metric: the value of the largest magnitude, with its sign (the bias is normal).
  std::vector<double> fin(3, 0.0);
  for (const auto& row : t.rows) {
    double& f = fin[static_cast<std::size_t>(std::stod(row[t.column("amp")]) - 1)];
    const double v = std::stod(row[t.column("fin")]);
    if (std::abs(v) > std::abs(f)) f = v;
  }
  std::istringstream fdata(slurp(dir / "o" / "plots" / "sweep_fin_vs_amp.csv"));
  bool negative = false;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(std::getline(fdata, line));
    EXPECT_EQ(std::stod(line.substr(line.find(',') + 1)), fin[static_cast<std::size_t>(i)]);
    negative = negative || fin[static_cast<std::size_t>(i)] < 0;
  }
  EXPECT_TRUE(negative) << "the seed should give a negative extreme somewhere, or this checks nothing about signs";
  r = cli({"sweep", "--spec", spec.string(), "-o", (dir / "q").string(), "-q"});
  EXPECT_EQ(r.out + r.err, "");  // quiet, and no terminal: no progress line
}

}  // namespace
}  // namespace blocksim
