#include "app/plot.hpp"

#include "app/external_tool.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "framework/comparison.hpp"
#include "framework/params.hpp"
#include "framework/output/results_folder.hpp"

extern char** environ;

namespace blocksim {

namespace fs = std::filesystem;
using nlohmann::json;

std::string gnuplot_command() {
  const char* env = std::getenv("BLOCKSIM_GNUPLOT");
  return env && *env ? env : "gnuplot";
}

std::string gnuplot_string(const std::string& s) {
  if (const std::string bad = describe_control_character(s); !bad.empty())
    throw std::invalid_argument("text for a plot contains " + bad + " (control characters are not allowed)");
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

namespace {

std::vector<std::string> csv_header(const fs::path& csv) {
  std::ifstream in(csv);
  if (!in) throw std::runtime_error("cannot read " + csv.string());
  std::string line;
  std::getline(in, line);
  std::vector<std::string> cols;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) cols.push_back(c);
  return cols;
}

// gnuplot's enhanced text treats _ and ^ as sub/superscripts.
std::string label_text(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '_' || c == '^' || c == '@' || c == '&' || c == '{' || c == '}') out += '\\';
    out += c;
  }
  return out;
}

}  // namespace

namespace {
// Runs gnuplot on the script without a shell (argv, not a command line): no path or name
// is ever interpreted by sh. Its output (stdout and stderr) is kept for the error message.
void run_gnuplot(const fs::path& script) {
  run_external_tool({gnuplot_command(), script.string()},
                    "install it with `apt-get install gnuplot-nox` (or point BLOCKSIM_GNUPLOT at it). "
                    "The results themselves are written.");
}
}  // namespace

std::vector<fs::path> make_comparison_plots(const Comparison& c, const fs::path& out_dir) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  // Data: one row per finished configuration; error over time, one column per configuration.
  std::ostringstream pts, eot;
  pts << "label,rhs_evals,wall_time,max_rel_error\n";
  for (const auto& r : c.rows)
    if (r.complete && r.max_rel_error > 0)
      pts << r.label << "," << r.rhs_evals << "," << r.wall_time << "," << r.max_rel_error << "\n";
  eot << "t";
  for (const auto& r : c.rows) eot << "," << r.label;
  eot << "\n";
  for (std::size_t g = 0; g < c.grid.size(); ++g) {
    eot << c.grid[g];
    for (const auto& r : c.rows) {
      const double e = r.error_over_time[g];
      eot << ",";
      if (std::isfinite(e) && e > 0) eot << e;
      else eot << "NaN";
    }
    eot << "\n";
  }
  const fs::path points = out_dir / "work_precision.csv", errors = out_dir / "error_over_time.csv";
  write_file_atomically(points, pts.str());
  write_file_atomically(errors, eot.str());
  const fs::path wp = out_dir / "work_precision.png", et = out_dir / "error_over_time.png";
  std::ostringstream gp;
  gp << "set terminal pngcairo size 1100,480 enhanced font 'DejaVu Sans,10'\n"
     << "set datafile separator ','\nset grid\nset logscale xy\nset offsets graph 0.15, graph 0.15, graph 0.3, graph 0.3\nset format x '10^{%L}'\nset format y '10^{%L}'\n"
     << "set output " << gnuplot_string(wp.string()) << "\n"
     << "set multiplot layout 1,2 title " << gnuplot_string(label_text("Work-precision: " + c.diagram + " (reference " + c.reference.label + ")")) << "\n"
     << "set xlabel 'RHS evaluations'\nset ylabel 'max relative error'\n"
     << "plot " << gnuplot_string(points.string()) << " every ::1 using 2:4 with points pt 7 ps 1.5 notitle, '' every ::1 using 2:4:(stringcolumn(1)) with labels offset char 0,1 font ',8' notitle\n"
     << "set xlabel 'integration wall time [s]'\n"
     << "plot " << gnuplot_string(points.string()) << " every ::1 using 3:4 with points pt 7 ps 1.5 notitle, '' every ::1 using 3:4:(stringcolumn(1)) with labels offset char 0,1 font ',8' notitle\n"
     << "unset multiplot\nset output\n"
     << "set terminal pngcairo size 1100,500 enhanced font 'DejaVu Sans,10'\n"
     << "unset logscale x\nset offsets 0, 0, 0, 0\nset format x '%g'\nset key outside right top\n"
     << "set output " << gnuplot_string(et.string()) << "\n"
     << "set title " << gnuplot_string(label_text("Error over time against " + c.reference.label)) << "\n"
     << "set xlabel 't [s]'\nset ylabel 'max relative error over the logged signals'\n"
     << "plot ";
  for (std::size_t i = 0; i < c.rows.size(); ++i)
    gp << (i ? ", " : "") << gnuplot_string(errors.string()) << " every ::1 using 1:" << i + 2 << " with lines lw 1.5 title "
       << gnuplot_string(label_text(c.rows[i].label + (c.rows[i].complete ? "" : " (failed)")));
  gp << "\nset output\n";
  const fs::path script = out_dir / "compare.gp";
  write_file_atomically(script, gp.str());
  run_gnuplot(script);
  return {wp, et};
}

std::vector<fs::path> make_plots(const json& plots, const std::vector<PlotRun>& runs, const fs::path& out_dir) {
  std::vector<fs::path> made;
  if (!plots.is_array() || plots.empty() || runs.empty()) return made;
  std::vector<std::vector<std::string>> headers;
  for (const auto& r : runs) headers.push_back(csv_header(r.dir / "signals.csv"));
  std::error_code ec;
  fs::create_directories(out_dir, ec);

  std::ostringstream gp;
  gp << "set terminal pngcairo size 1100," << 360 << " enhanced font 'DejaVu Sans,10' linewidth 1.5\n"
     << "set datafile separator ','\nset grid\nset key outside right top\nset format y '%.3g'\n";
  const char* styles[] = {"lc rgb '#1f77b4'", "lc rgb '#d62728'", "lc rgb '#2ca02c'", "lc rgb '#ff7f0e'",
                          "lc rgb '#9467bd'", "lc rgb '#8c564b'"};
  for (const auto& f : plots) {
    const auto& panels = f["panels"];
    const fs::path png = out_dir / f["file"].get<std::string>();
    gp << "set terminal pngcairo size 1100," << 120 + 300 * panels.size()
       << " enhanced font 'DejaVu Sans,10' linewidth 1.5\n";
    gp << "set output " << gnuplot_string(png.string()) << "\n";
    gp << "set multiplot layout " << panels.size() << ",1 title "
       << gnuplot_string(label_text(f.value("title", std::string()))) << " font ',12'\n";
    for (const auto& pan : panels) {
      gp << "set xlabel 't [s]'\nset ylabel " << gnuplot_string(label_text(pan.value("ylabel", std::string()))) << "\n";
      if (pan.contains("yrange"))
        gp << "set yrange [" << pan["yrange"][0].get<double>() << ":" << pan["yrange"][1].get<double>() << "]\n";
      else
        gp << "set autoscale y\n";
      const double skip = pan.value("skip_until", -1e300);
      gp << "plot ";
      int k = 0;  // series index: the colour; the run index is the dash pattern
      bool first = true;
      for (const auto& ser : pan["series"]) {
        const std::string sig = ser["signal"].get<std::string>();
        for (std::size_t r = 0; r < runs.size(); ++r) {
          const auto& h = headers[r];
          // The signal by its name, or inside a subsystem ("controller/saturation.y[0]" for
          // "saturation.y[0]"), so runs of flat and hierarchical diagrams overlay.
          std::size_t col = 0;
          for (std::size_t c = 0; c < h.size(); ++c)
            if (h[c] == sig) col = c + 1;
          for (std::size_t c = 0; c < h.size() && col == 0; ++c)
            if (h[c].size() > sig.size() && h[c].ends_with("/" + sig)) col = c + 1;
          if (col == 0) continue;  // not logged in this run
          std::string label = ser.value("label", sig);
          if (!runs[r].label.empty()) label += " " + runs[r].label;
          if (!first) gp << ", \\\n     ";
          first = false;
          gp << gnuplot_string((runs[r].dir / "signals.csv").string()) << " every ::1 using 1:($1 >= "
             << fmt_number(skip) << " ? $" << col << " : NaN) with lines " << styles[k % 6]
             << " dt " << (r % 5) + 1 << " title " << gnuplot_string(label_text(label));
        }
        ++k;
      }
      gp << "\n";
    }
    gp << "unset multiplot\nset output\n";
    made.push_back(png);
  }

  const fs::path script = out_dir / "plots.gp";
  write_file_atomically(script, gp.str());
  run_gnuplot(script);
  return made;
}

}  // namespace blocksim
