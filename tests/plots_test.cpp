// Plots as a user sees them: a default figure for a diagram without "plots", scripts that
// rerun from any folder, SVG and PDF beside PNG, |y| on a log axis, a colour per run when
// runs are overlaid, and a work-precision plot with a legend coloured by solver family.
// Every figure is drawn by the real gnuplot and checked by its file's magic bytes.
#include <spawn.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <cstdio>

#include "app/plot.hpp"
#include "tests/cli_support.hpp"
#include "tests/test_support.hpp"

extern char** environ;

namespace blocksim::testing {
namespace {

namespace fs = std::filesystem;

bool starts_with_bytes(const fs::path& p, const std::string& magic) {
  return slurp(p).compare(0, magic.size(), magic) == 0;
}
const std::string kPng = "\x89PNG";

// The colours (lc rgb '#rrggbb') of the curves of the first `plot` command after `after`.
std::vector<std::string> colours_of_plot(const std::string& script, const std::string& after = "") {
  const auto from = after.empty() ? 0 : script.find(after);
  const auto start = script.find("\nplot ", from);
  const auto end = script.find("\nset ", start);
  const std::string cmd = script.substr(start, end - start);
  std::vector<std::string> out;
  const std::regex lc("lc rgb '(#[0-9a-f]{6})'");
  for (std::sregex_iterator it(cmd.begin(), cmd.end(), lc), e; it != e; ++it) out.push_back((*it)[1]);
  return out;
}

// Runs gnuplot on a script from another working folder (argv, no shell).
int run_gnuplot_in(const fs::path& cwd, const fs::path& script) {
  const fs::path here = fs::current_path();
  fs::current_path(cwd);
  const std::string prog = gnuplot_command();
  std::vector<char*> argv = {const_cast<char*>(prog.c_str()), const_cast<char*>(script.c_str()), nullptr};
  pid_t pid = 0;
  int status = -1;
  if (posix_spawnp(&pid, prog.c_str(), nullptr, nullptr, argv.data(), environ) == 0) waitpid(pid, &status, 0);
  fs::current_path(here);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(Plots, ADiagramWithoutPlotsGetsAPanelPerLoggedPortAndTheScriptRerunsFromAnyFolder) {
  const fs::path out = temp_dir("default_plots");
  const auto r =
      cli({"run", source_path("diagrams/mass_spring_damper_pd.json"), "--out", out.string(), "--plot", "-q"});
  ASSERT_EQ(r.rc, 0) << r.err;
  ASSERT_TRUE(fs::exists(out / "signals.png")) << "no default figure";
  EXPECT_TRUE(starts_with_bytes(out / "signals.png", kPng));
  const std::string gp = slurp(out / "plots.gp");
  for (const char* port : {"'reference.y'", "'plant.y'", "'limit.y'"})
    EXPECT_NE(gp.find("set ylabel " + std::string(port)), std::string::npos) << port << " has no panel\n" << gp;
  // Every quoted path is absolute: the script draws the same figure from another folder.
  const std::regex quoted("'([^']*\\.(csv|png))'");
  int paths = 0;
  for (std::sregex_iterator it(gp.begin(), gp.end(), quoted), e; it != e; ++it, ++paths)
    EXPECT_EQ((*it)[1].str().front(), '/') << (*it)[1];
  EXPECT_GE(paths, 4);
  fs::remove(out / "signals.png");
  ASSERT_EQ(run_gnuplot_in(fs::temp_directory_path(), fs::absolute(out / "plots.gp")), 0);
  EXPECT_TRUE(fs::exists(out / "signals.png")) << "plots.gp did not redraw from another folder";
}

TEST(Plots, SvgAndPdfFiguresAndALogScaleOfTheMagnitude) {
  const fs::path dir = temp_dir("plot_formats");
  fs::create_directories(dir);
  nlohmann::json d = nlohmann::json::parse(slurp(source_path("diagrams/mass_spring_damper_pd.json")));
  const nlohmann::json panel = {
      {"ylabel", "error"},
      {"log_y", true},
      {"series",
       {{{"signal", "plant.y[0]"}, {"label", "x"}}, {{"signal", "reference.y[0]"}, {"label", "r"}, {"dashed", true}}}}};
  d["plots"] = {{{"file", "a.svg"}, {"panels", {panel}}},
                {{"file", "b.pdf"}, {"panels", {panel}}},
                {{"file", "c.png"}, {"panels", {panel}}}};
  std::ofstream(dir / "d.json") << d.dump();
  const auto r = cli({"run", (dir / "d.json").string(), "--out", (dir / "r").string(), "--plot", "-q"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_NE(slurp(dir / "r" / "a.svg").find("<svg"), std::string::npos);
  EXPECT_TRUE(starts_with_bytes(dir / "r" / "b.pdf", "%PDF"));
  EXPECT_TRUE(starts_with_bytes(dir / "r" / "c.png", kPng));
  const std::string gp = slurp(dir / "r" / "plots.gp");
  EXPECT_NE(gp.find("set terminal svg"), std::string::npos);
  EXPECT_NE(gp.find("set terminal pdfcairo"), std::string::npos);
  EXPECT_NE(gp.find("set logscale y"), std::string::npos);
  EXPECT_NE(gp.find("abs($"), std::string::npos) << "log_y plots |y| (signed errors)";
  EXPECT_NE(gp.find("title '|x|'"), std::string::npos);
  EXPECT_NE(gp.find("dt 2 lw 2 title '|r|'"), std::string::npos) << "the dashed series";
  // A figure file with another extension is refused where it is written.
  d["plots"] = {{{"file", "a.jpg"}, {"panels", {panel}}}};
  std::ofstream(dir / "bad.json") << d.dump();
  const auto bad = cli({"check", (dir / "bad.json").string()});
  EXPECT_EQ(bad.rc, 2);
  EXPECT_THAT(bad.err,
              ::testing::HasSubstr(
                  "/plots/0/file: plot needs \"file\": a file name without folders ending in .png, .svg or .pdf"));
}

// An XY panel ("x": a column) draws each series against that column: gnuplot itself, told
// to write the points it plots as a table instead of a figure, gives back the CSV's pairs.
TEST(Plots, AnXyPanelDrawsTheSeriesAgainstItsXColumn) {
  const fs::path dir = temp_dir("plot_xy");
  fs::create_directories(dir);
  nlohmann::json d = nlohmann::json::parse(slurp(source_path("diagrams/stiff/van_der_pol.json")));
  d["simulation"]["t_final"] = 0.2;
  d["plots"] = {{{"file", "phase.png"},
                 {"panels", {{{"x", "vdp.y[0]"}, {"xlabel", "y_1"}, {"series", {{{"signal", "vdp.y[1]"}}}}}}}}};
  std::ofstream(dir / "d.json") << d.dump();
  const auto r = cli({"run", (dir / "d.json").string(), "--out", (dir / "r").string(), "--plot", "-q"});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(starts_with_bytes(dir / "r" / "phase.png", kPng));
  std::string gp = slurp(dir / "r" / "plots.gp");
  EXPECT_NE(gp.find("set xlabel 'y\\_1'"), std::string::npos) << gp;
  // The same script, writing the plotted points instead of the figure.
  gp = std::regex_replace(gp, std::regex("set terminal [^\n]*\n"), "");
  gp = std::regex_replace(gp, std::regex("set output '[^']+'\n"), "set table '" + (dir / "table.txt").string() + "'\n");
  gp = std::regex_replace(gp, std::regex("(un)?set multiplot[^\n]*\n"), "");
  gp = std::regex_replace(gp, std::regex("set output\n"), "unset table\n");
  // (a table prints the numbers in the axes' formats: every digit, here)
  gp = std::regex_replace(gp, std::regex("set format y '[^']+'\n"), "set format y '%.15g'\nset format x '%.15g'\n");
  std::ofstream(dir / "table.gp") << gp;
  ASSERT_EQ(run_gnuplot_in(dir, dir / "table.gp"), 0);
  std::vector<std::pair<double, double>> plotted;
  std::istringstream table(slurp(dir / "table.txt"));
  for (std::string line; std::getline(table, line);) {
    double x = 0, y = 0;
    if (line.empty() || line[0] == '#' || std::sscanf(line.c_str(), "%lf %lf", &x, &y) != 2) continue;
    plotted.emplace_back(x, y);
  }
  std::vector<std::pair<double, double>> rows;
  std::istringstream csv(slurp(dir / "r" / "signals.csv"));
  std::string line;
  std::getline(csv, line);
  ASSERT_EQ(line, "t,event,vdp.y[0],vdp.y[1]");
  while (std::getline(csv, line)) {
    double t = 0, y0 = 0, y1 = 0;
    int e = 0;
    if (std::sscanf(line.c_str(), "%lf,%d,%lf,%lf", &t, &e, &y0, &y1) == 4) rows.emplace_back(y0, y1);
  }
  ASSERT_EQ(plotted.size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_NEAR(plotted[i].first, rows[i].first, 1e-12 * (1 + std::abs(rows[i].first))) << i;
    EXPECT_NEAR(plotted[i].second, rows[i].second, 1e-12 * (1 + std::abs(rows[i].second))) << i;
  }
  // An x that is not logged is named at its place.
  d["plots"][0]["panels"][0]["x"] = "vdp.y[2]";
  std::ofstream(dir / "bad.json") << d.dump();
  const auto bad = cli({"check", (dir / "bad.json").string()});
  EXPECT_EQ(bad.rc, 2);
  EXPECT_THAT(bad.err, ::testing::HasSubstr("/plots/0/panels/0/x: signal \"vdp.y[2]\": vdp.y is logged but has 2"));
}

TEST(Plots, EightOverlaidRunsHaveEightColours) {
  const fs::path dir = temp_dir("overlay8");
  const fs::path first = dir / "run0";
  ASSERT_EQ(cli({"run", source_path("diagrams/mass_spring_damper_pd.json"), "--out", first.string(), "-q"}).rc, 0);
  std::vector<std::string> args = {"plot"};
  for (int i = 0; i < 8; ++i) {
    const fs::path d = dir / ("run" + std::to_string(i));
    if (i > 0) fs::copy(first, d, fs::copy_options::recursive);
    args.push_back(d.string());
  }
  args.insert(args.end(), {"--out", (dir / "fig").string()});
  const auto r = cli(args);
  ASSERT_EQ(r.rc, 0) << r.err;
  const auto colours = colours_of_plot(slurp(dir / "fig" / "plots.gp"));
  ASSERT_GE(colours.size(), 8u);
  // One series of the first panel per run: the first eight curves.
  const std::set<std::string> distinct(colours.begin(), colours.begin() + 8);
  EXPECT_EQ(distinct.size(), 8u) << "runs share a colour";
}

TEST(Plots, TheWorkPrecisionPlotHasALegendColouredBySolverFamily) {
  const fs::path out = temp_dir("wp_legend");
  const auto r =
      cli({"compare", source_path("diagrams/mass_spring_damper_pd.json"), "--solvers", "bdf:rtol=1e-4", "bdf:rtol=1e-6",
           "adams:rtol=1e-5", "rk4:dt=1e-3", "--reference", "bdf:rtol=1e-10", "--out", out.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_TRUE(starts_with_bytes(out / "work_precision.png", kPng));
  const std::string gp = slurp(out / "compare.gp");
  // The second panel (wall time) carries the legend: one titled point per configuration.
  const auto second = gp.find("set xlabel 'integration wall time [s]'");
  ASSERT_NE(second, std::string::npos);
  const std::string cmd = gp.substr(second, gp.find('\n', gp.find("plot ", second)) - second);
  for (const char* label : {"bdf:rtol=1e-4", "bdf:rtol=1e-6", "adams:rtol=1e-5", "rk4:dt=1e-3"})
    EXPECT_NE(cmd.find(std::string("title '") + label + "'"), std::string::npos) << label << "\n" << cmd;
  const auto c = colours_of_plot(gp, "set xlabel 'integration wall time [s]'");
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0], c[1]) << "two BDF runs, one colour";
  EXPECT_NE(c[0], c[2]);
  EXPECT_NE(c[2], c[3]);
  EXPECT_EQ(gp.find("with labels"), std::string::npos) << "no point labels to overlap";
}

}  // namespace
}  // namespace blocksim::testing
