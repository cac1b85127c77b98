// Sampled subsystems (framework/solve/sampled_subsystem.hpp): a subsystem with "sample_time"
// samples its inputs, advances its inner continuous blocks over each period with a
// fixed-step method and holds its outputs. Each test against a closed form or a second,
// independent computation.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <complex>
#include <fstream>
#include <string>

#include "blocks/standard_blocks.hpp"
#include "tests/test_support.hpp"
#include "cli_support.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;
using testing::cli;

using testing::registry;  // every built-in block (tests/test_support.hpp)

// A folder holding subsystem files, and a loader for diagrams next to them.
struct Folder {
  fs::path dir;
  explicit Folder(const std::string& name) : dir(testing::temp_dir(name)) { fs::create_directories(dir); }
  ~Folder() { fs::remove_all(dir); }
  void write(const std::string& file, const json& j) const { std::ofstream(dir / file) << j.dump(2); }
  LoadedDiagram load(const json& d) const {
    return load_diagram_text(d.dump(), registry(), (dir / "top.json").string());
  }
};

// Rows at the sample instants k T: (k, value of `col`).
std::vector<std::pair<long, double>> at_samples(const SimulationResult& r, const std::string& col, double T) {
  std::vector<std::pair<long, double>> out;
  const int c = r.column(col);
  EXPECT_GE(c, 0) << col;
  for (std::size_t i = 0; i < r.rows(); ++i) {
    const long k = std::lround(r.times[i] / T);
    if (std::abs(r.times[i] - k * T) < 1e-12)
      out.emplace_back(k, r.values[i * r.columns.size() + static_cast<std::size_t>(c)]);
  }
  return out;
}

TEST(SampledSubsystem, AGainSampledInASubsystemIsTheZohLoopExactlyAtTheSamples) {
  // x' = -a x + b u, u = -K x computed by a gain inside a subsystem sampled every T: at
  // the samples x_(k+1) = (e^(-aT) - K b (1 - e^(-aT)) / a) x_k, and between them the
  // torque is the one of the last sample.
  const double a = 2.0, b = 3.0, K = 1.5, T = 0.05;
  Folder f("sampled_gain");
  f.write("ctl.json", {{"name", "ctl"},
                       {"interface", {{"inputs", {{"y", "k.u"}}}, {"outputs", {{"u", "k.y"}}}}},
                       {"blocks", {{{"name", "k"}, {"type", "gain"}, {"params", {{"k", -K}}}}}}});
  const json d = {{"name", "loop"},
                  {"blocks",
                   {{{"name", "plant"},
                     {"type", "state_space"},
                     {"params", {{"A", {{-a}}}, {"B", {{b}}}, {"C", {{1.0}}}, {"x0", 1.0}}}},
                    {{"name", "c"}, {"subsystem", "ctl.json"}, {"sample_time", T}}}},
                  {"connections", {{{"from", "plant.y"}, {"to", "c.y"}}, {{"from", "c.u"}, {"to", "plant.u"}}}},
                  {"log", {"plant.y", "c/k.y"}},
                  {"simulation", {{"t_final", 1.0}, {"output_interval", T / 2}, {"rtol", 1e-10}, {"atol", 1e-12}}}};
  LoadedDiagram ld = f.load(d);
  const SimulationResult r = simulate(*ld.diagram, ld.spec.simulation);
  ASSERT_TRUE(r.complete) << r.failure;
  const double phi = std::exp(-a * T), m = phi - b * (1 - phi) / a * K;
  int n = 0;
  for (const auto& [k, x] : at_samples(r, "plant.y[0]", T)) {
    EXPECT_NEAR(x, std::pow(m, k), 1e-8) << "k = " << k;
    ++n;
  }
  EXPECT_GE(n, 20);
  // The inner signal, logged by its name, is held: at (k + 1/2) T it is -K x_k.
  for (const auto& [k2, u] : at_samples(r, "c/k.y[0]", T / 2))
    if (k2 % 2 == 1) {
      EXPECT_NEAR(u, -K * std::pow(m, k2 / 2), 1e-8) << "t = " << k2 * T / 2;
    }
  EXPECT_EQ(r.sample_hits, 19);
  EXPECT_EQ(ld.diagram->block_type(ld.diagram->find_block("c")), "sampled_subsystem");
}

// A first-order lag y' = p (u - y) inside a subsystem sampled every T with u = 1: the
// method's recurrence y_(k+1) - 1 = R(-p T / m)^m (y_k - 1), R the method's stability
// polynomial (1 + z for Euler, the exponential's Taylor polynomial of degree 4 for RK4,
// the exponential itself for "exact").
TEST(SampledSubsystem, InnerStatesAdvanceByTheMethodsRecurrence) {
  const double p = 20.0, T = 0.01;
  Folder f("sampled_lag");
  f.write("lag.json",
          {{"name", "lag"},
           {"interface", {{"inputs", {{"u", "ss.u"}}}, {"outputs", {{"y", "ss.y"}}}}},
           {"blocks",
            {{{"name", "ss"}, {"type", "state_space"}, {"params", {{"A", {{-p}}}, {"B", {{p}}}, {"C", {{1.0}}}}}}}}});
  struct Case {
    const char* method;
    int substeps;
  };
  for (const Case c : {Case{"euler", 1}, Case{"rk4", 1}, Case{"rk4", 3}, Case{"euler", 4}, Case{"exact", 1}}) {
    const json d = {{"name", "lag_run"},
                    {"blocks",
                     {{{"name", "one"}, {"type", "constant"}, {"params", {{"value", 1.0}}}},
                      {{"name", "lag"},
                       {"subsystem", "lag.json"},
                       {"sample_time", T},
                       {"method", c.method},
                       {"substeps", c.substeps}},
                      {{"name", "i"}, {"type", "integrator"}}}},
                    {"connections", {{{"from", "one.y"}, {"to", "lag.u"}}, {{"from", "lag.y"}, {"to", "i.u"}}}},
                    {"log", {"lag.y", "i.y"}},
                    {"simulation", {{"t_final", 0.3}, {"output_interval", T}}}};
    LoadedDiagram ld = f.load(d);
    const SimulationResult r = simulate(*ld.diagram, ld.spec.simulation);
    ASSERT_TRUE(r.complete) << r.failure;
    const double z = -p * T / c.substeps;
    const std::string m = c.method;
    const double R1 =
        m == "euler" ? 1 + z : (m == "rk4" ? 1 + z + z * z / 2 + z * z * z / 6 + z * z * z * z / 24 : std::exp(z));
    const double R = std::pow(R1, c.substeps);
    int n = 0;
    for (const auto& [k, y] : at_samples(r, "lag/ss.y[0]", T)) {
      EXPECT_NEAR(y, 1 - std::pow(R, k), 1e-13) << c.method << " x" << c.substeps << " k = " << k;
      ++n;
    }
    EXPECT_GE(n, 29);
    // The integrator downstream sees the held output: i(t_k) = T * sum_(j<k) y_j.
    double sum = 0;
    for (const auto& [k, iv] : at_samples(r, "i.y[0]", T)) {
      EXPECT_NEAR(iv, T * sum, 1e-9) << c.method << " k = " << k;
      sum += 1 - std::pow(R, k);
    }
  }
}

// Figure 5's controller sampled at the paper's Ts = 1e-4 s. The observer's poles are the
// roots of s^2 + h1 s + h2 (h1 = 1e4, h2 = 1e8): |s| = 1e4 at 120 degrees, where forward
// Euler's factor 1 + s Ts has modulus exactly 1 at Ts = 1e-4, and below 1 for any smaller
// Ts; RK4's is 0.61. So Euler fails at 1e-4 and tracks at 9e-5, RK4 tracks at 1e-4.
TEST(SampledSubsystem, Figure5EulerFailsOnTheUnitCircleAndTracksInsideIt) {
  const double h1 = 1e4, h2 = 1e8;
  const std::complex<double> s = (-h1 + std::sqrt(std::complex<double>(h1 * h1 - 4 * h2))) / 2.0;
  EXPECT_NEAR(std::abs(1.0 + s * 1e-4), 1.0, 1e-12);
  EXPECT_LT(std::abs(1.0 + s * 9e-5), 1.0);
  auto run = [](const std::string& method, double ts) {
    LoadOptions o;
    o.set = {{"controller.method", method},
             {"controller.sample_time", ts},
             {"simulation.dt", ts},
             {"simulation.t_final", 1.0}};
    LoadedDiagram d =
        load_diagram(std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_sampled_estimator49.json", registry(), o);
    return simulate(*d.diagram, d.spec.simulation);
  };
  const SimulationResult euler = run("euler", 1e-4);
  EXPECT_FALSE(euler.complete);
  EXPECT_NE(euler.failure.find("controller/"), std::string::npos) << euler.failure;
  for (const auto& [m, ts] : {std::pair<std::string, double>{"euler", 9e-5}, {"rk4", 1e-4}}) {
    const SimulationResult r = run(m, ts);
    ASSERT_TRUE(r.complete) << m << ": " << r.failure;
    double worst = 0;
    const int c0 = r.column("tracking_error.y[0]"), c1 = r.column("tracking_error.y[1]");
    for (std::size_t i = 0; i < r.rows(); ++i)
      if (r.times[i] >= 0.5)
        worst = std::max(
            {worst, std::abs(r.values[i * r.columns.size() + c0]), std::abs(r.values[i * r.columns.size() + c1])});
    EXPECT_LT(worst, 1e-4) << m << " at Ts = " << ts;
  }
}

// Why figure 5's sampled tracking error is not monotonic in the sample time (README,
// "Discrete time", "Not monotonic in Ts"). Two parts of opposite sign: the sampling itself
// (the law acts on a measurement up to Ts old and holds its torque for Ts), which grows
// with Ts, and RK4's error on the 1e4 rad/s observer in one step per sample, whose local
// error is z^5 / 120 (z = s Ts, |s| = 1e4). Four RK4 substeps leave the first part almost
// alone (|z| / 4): the difference between one and four substeps is the second part, and
// where it reaches the first (about Ts = 2.05e-4) the error changes sign.
TEST(SampledSubsystem, Figure5ErrorIsTheSamplingLagLessRk4sObserverError) {
  struct Error {
    double max_abs = 0, at_end = 0;  // of e1 on [1, 3.9] s, and e1(3.9)
  };
  auto run = [](int substeps, double ts) {
    LoadOptions o;
    o.set = {{"controller.sample_time", ts},
             {"controller.substeps", substeps},
             {"simulation.dt", 1e-5},
             {"simulation.t_final", 3.9},
             {"simulation.output_interval", 1e-3}};
    LoadedDiagram d =
        load_diagram(std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_sampled_estimator49.json", registry(), o);
    const SimulationResult r = simulate(*d.diagram, d.spec.simulation);
    EXPECT_TRUE(r.complete) << substeps << " substeps, Ts = " << ts << ": " << r.failure;
    Error e;
    const int c = r.column("tracking_error.y[0]");
    for (std::size_t i = 0; i < r.rows(); ++i)
      if (r.times[i] >= 1.0) {
        e.at_end = r.values[i * r.columns.size() + static_cast<std::size_t>(c)];
        e.max_abs = std::max(e.max_abs, std::abs(e.at_end));
      }
    return e;
  };
  const std::vector<double> ts = {5e-5, 1e-4, 1.5e-4, 2e-4};
  std::vector<Error> one, four;
  for (double t : ts) {
    one.push_back(run(1, t));
    four.push_back(run(4, t));
  }
  for (std::size_t k = 0; k < ts.size(); ++k) {
    // The sampling part: the same sign throughout, growing with Ts.
    EXPECT_LT(four[k].at_end, 0.0) << ts[k];
    if (k > 0) {
      EXPECT_GT(four[k].max_abs, 1.5 * four[k - 1].max_abs) << ts[k];
    }
    // RK4's part takes some of it back: one step per sample tracks better than four.
    EXPECT_LT(one[k].max_abs, four[k].max_abs) << ts[k];
  }
  // ... and grows as RK4's local error, Ts^5: doubling Ts multiplies it by about 32.
  const double gap1 = four[1].max_abs - one[1].max_abs, gap2 = four[3].max_abs - one[3].max_abs;
  EXPECT_GT(gap2 / gap1, 16.0);
  EXPECT_LT(gap2 / gap1, 64.0);
  // The user's observation: 1e-4 -> 1.5e-4 grows, 1.5e-4 -> 2e-4 falls; past the
  // cancellation the error has changed sign.
  EXPECT_GT(one[2].max_abs, one[1].max_abs);
  EXPECT_LT(one[3].max_abs, 0.5 * one[2].max_abs);
  EXPECT_LT(one[3].at_end, 0.0);
  EXPECT_GT(run(1, 2.2e-4).at_end, 0.0);
}

// The sampled diagram is the continuous one with the sampling said on the command line.
TEST(SampledSubsystem, SetOnTheCommandLineSamplesAContinuousSubsystemAsTheFileDoes) {
  const std::string dir = std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/";
  LoadOptions o;
  o.set = {{"controller.sample_time", 1e-4},
           {"controller.method", "rk4"},
           {"simulation.solver", "rk4"},
           {"simulation.output_interval", 1e-3},
           {"simulation.t_final", 0.5}};
  LoadedDiagram a = load_diagram(dir + "fig5_nmpc_estimator49.json", registry(), o);
  o.set = {{"simulation.t_final", 0.5}};
  LoadedDiagram b = load_diagram(dir + "fig5_sampled_estimator49.json", registry(), o);
  const SimulationResult ra = simulate(*a.diagram, a.spec.simulation), rb = simulate(*b.diagram, b.spec.simulation);
  ASSERT_TRUE(ra.complete && rb.complete) << ra.failure << rb.failure;
  EXPECT_EQ(ra.columns, rb.columns);
  EXPECT_EQ(ra.values, rb.values);
  EXPECT_EQ(ra.sample_hits, 4999);
}

TEST(SampledSubsystem, BadSamplingIsReportedWhereItIsWritten) {
  Folder f("sampled_bad");
  f.write("ctl.json", {{"name", "ctl"},
                       {"interface", {{"inputs", {{"y", "k.u"}}}, {"outputs", {{"u", "k.y"}}}}},
                       {"blocks", {{{"name", "k"}, {"type", "gain"}, {"params", {{"k", -1.0}}}}}}});
  f.write("dctl.json", {{"name", "dctl"},
                        {"interface", {{"inputs", {{"y", "d.u"}}}, {"outputs", {{"u", "d.y"}}}}},
                        {"blocks", {{{"name", "d"}, {"type", "unit_delay"}, {"params", {{"sample_time", 0.1}}}}}}});
  auto with = [](json entry) {
    return json{{"name", "top"},
                {"blocks", {{{"name", "plant"}, {"type", "integrator"}}, entry}},
                {"connections", {{{"from", "plant.y"}, {"to", "c.y"}}, {{"from", "c.u"}, {"to", "plant.u"}}}},
                {"simulation", {{"t_final", 1.0}}}};
  };
  struct Case {
    json entry;
    std::string path, message;
  };
  const json sub = {{"name", "c"}, {"subsystem", "ctl.json"}};
  auto plus = [&](json extra) {
    json e = sub;
    e.update(extra);
    return e;
  };
  for (const auto& c : std::vector<Case>{
           {plus({{"sample_time", -0.1}}), "/blocks/1/sample_time", "the period Ts = -0.1 must be > 0"},
           {plus({{"sample_time", {0.1, 0.2}}}), "/blocks/1/sample_time", "the offset 0.2 must be in [0, Ts)"},
           {plus({{"sample_time", "fast"}}), "/blocks/1/sample_time", "sample_time must be Ts or [Ts, offset]"},
           {plus({{"sample_time", 0.1}, {"method", "rk45"}}), "/blocks/1/method",
            "method must be \"euler\", \"rk4\" or \"exact\""},
           {plus({{"sample_time", 0.1}, {"substeps", 0}}), "/blocks/1/substeps", "substeps must be a whole number"},
           {plus({{"method", "euler"}}), "/blocks/1/method", "give its \"sample_time\" too"},
           {json{{"name", "c"}, {"subsystem", "dctl.json"}, {"sample_time", 0.1}}, "/blocks/1/sample_time",
            "its block \"c/d\" (unit_delay) is discrete"},
           {json{{"name", "c"}, {"type", "gain"}, {"sample_time", 0.1}}, "/blocks/1/sample_time",
            "belongs to a subsystem entry"}}) {
    try {
      f.load(with(c.entry));
      ADD_FAILURE() << "accepted: " << c.entry.dump();
    } catch (const InputError& e) {
      bool found = false;
      for (const auto& d : e.diagnostics().items())
        found = found || (d.path == c.path && d.message.find(c.message) != std::string::npos);
      EXPECT_TRUE(found) << c.entry.dump() << "\n" << e.what();
    }
  }
}

// "exact" is e^(M Ts) with M the inner Jacobian: a nonlinear inner block is refused at the
// first hit where its derivatives are not M x.
TEST(SampledSubsystem, ExactRefusesANonlinearInnerBlockWithTheReason) {
  Folder f("sampled_exact_nonlinear");
  f.write("sq.json", {{"name", "sq"},
                      {"interface", {{"inputs", {{"u", "e.u"}}}, {"outputs", {{"y", "i.y"}}}}},
                      {"blocks",
                       {{{"name", "e"},
                         {"type", "expression"},
                         {"params", {{"inputs", {{"u", 1}}}, {"outputs", {{"y", "u[0] * u[0]"}}}}}},
                        {{"name", "i"}, {"type", "integrator"}}}},
                      {"connections", {{{"from", "e.y"}, {"to", "i.u"}}}}});
  const json d = {{"name", "nl"},
                  {"blocks",
                   {{{"name", "c"}, {"type", "constant"}, {"params", {{"value", 2.0}}}},
                    {{"name", "s"}, {"subsystem", "sq.json"}, {"sample_time", 0.1}, {"method", "exact"}},
                    {{"name", "g"}, {"type", "gain"}}}},
                  {"connections", {{{"from", "c.y"}, {"to", "s.u"}}, {{"from", "s.y"}, {"to", "g.u"}}}},
                  {"simulation", {{"t_final", 1.0}}}};
  LoadedDiagram ld = f.load(d);
  const SimulationResult r = simulate(*ld.diagram, ld.spec.simulation);
  EXPECT_FALSE(r.complete);
  EXPECT_NE(r.failure.find("method \"exact\" needs linear time-invariant inner blocks"), std::string::npos)
      << r.failure;
}

// compare on a sampled diagram; its default reference is RK4 at a tenth of the sample
// time (BDF at 1e-12 restarting at every hit runs out of steps on the 5 s run).
TEST(SampledSubsystem, CompareRunsOnTheSampledDiagram) {
  const fs::path out = testing::temp_dir("sampled_compare");
  const auto r = cli({"compare", std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_sampled_estimator49.json", "--out",
                      out.string(), "--t-final", "0.2", "--solvers", "rk4:dt=1e-4", "adams", "--no-plots"});
  EXPECT_EQ(r.rc, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("reference rk4:dt=1e-05: the diagram has sample hits (every 0.0001 s)"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("rk4"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("adams"), std::string::npos) << r.out;
  fs::remove_all(out);
}

// results/x/diagram.flat.json records the sampled subsystem (its ports and sampling), so
// running it is the sampled run bit for bit; --set samples it as in the original diagram.
TEST(SampledSubsystem, TheFlatFileOfASampledRunIsThatRun) {
  const fs::path dir = testing::temp_dir("sampled_flat");
  const std::string fig = std::string(BLOCKSIM_SOURCE_DIR) + "/diagrams/fig5_sampled_estimator49.json";
  auto run = [&](const std::string& file, const std::string& out, std::vector<std::string> extra) {
    std::vector<std::string> args = {"run", file, "--out", (dir / out).string(), "--t-final", "0.3", "-q"};
    args.insert(args.end(), extra.begin(), extra.end());
    const auto r = cli(args);
    EXPECT_EQ(r.rc, 0) << r.err;
    return testing::slurp(dir / out / "signals.csv");
  };
  const std::string a = run(fig, "a", {});
  const std::string flat = (dir / "a" / "diagram.flat.json").string();
  const json fj = json::parse(testing::slurp(flat));
  ASSERT_EQ(fj["subsystems"].size(), 1u) << fj.dump(1);
  EXPECT_EQ(fj["subsystems"][0]["sample_time"], 1e-4);
  EXPECT_EQ(fj["subsystems"][0]["outputs"]["u"], "controller/saturation.y");
  EXPECT_EQ(run(flat, "b", {}), a);
  const auto stats = json::parse(testing::slurp(dir / "b" / "stats.json"));
  EXPECT_EQ(stats["events"]["sample_hits"], 2999) << stats.dump(1);
  // Resampled on the command line: the flat file and the diagram agree, and differ from a.
  const std::string c = run(flat, "c", {"--set", "controller.sample_time=5e-5", "--set", "simulation.dt=5e-5"});
  EXPECT_EQ(run(fig, "d", {"--set", "controller.sample_time=5e-5", "--set", "simulation.dt=5e-5"}), c);
  EXPECT_NE(c, a);
  // A flat file's inner parameters are set by their full names.
  EXPECT_NE(run(flat, "e", {"--set", "controller/law.K1=50"}), a);
  // "subsystems" entries are checked where they are written.
  json bad = fj;
  bad["subsystems"][0]["method"] = "rk45";
  bad["subsystems"][0]["outputs"]["u"] = 3;
  std::ofstream(dir / "bad.json") << bad.dump();
  auto r = cli({"check", (dir / "bad.json").string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("/subsystems/0/outputs/u"), std::string::npos) << r.err;
  bad["subsystems"][0]["outputs"]["u"] = "controller/saturation.y";
  std::ofstream(dir / "bad.json", std::ios::trunc) << bad.dump();
  r = cli({"check", (dir / "bad.json").string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("/subsystems/0/method"), std::string::npos) << r.err;
  bad.erase("flattened");
  std::ofstream(dir / "bad.json", std::ios::trunc) << bad.dump();
  r = cli({"check", (dir / "bad.json").string()});
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.err.find("belongs to a flattened diagram"), std::string::npos) << r.err;
  fs::remove_all(dir);
}

}  // namespace
}  // namespace blocksim
