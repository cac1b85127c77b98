#include "app/plot.hpp"

#include "app/external_tool.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <iomanip>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "framework/analysis/comparison.hpp"
#include "framework/core/params.hpp"
#include "framework/output/results_folder.hpp"
#include "framework/sweep/sweep_runner.hpp"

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

namespace {}  // namespace

std::vector<std::string> csv_columns(const fs::path& csv) {
  std::ifstream in(csv);
  if (!in) throw std::runtime_error("cannot read " + csv.string());
  std::string line;
  std::getline(in, line);
  std::vector<std::string> cols;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) cols.push_back(c);
  return cols;
}

namespace {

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
// An absolute path, so that the written script runs from any folder.
std::string abs_path(const fs::path& p) {
  std::error_code ec;
  return fs::absolute(p, ec).lexically_normal().string();
}

// Runs gnuplot on the script without a shell (argv, not a command line): no path or name
// is ever interpreted by sh. Its output (stdout and stderr) is kept for the error message.
//
// `text` is saved as `script` for the user to run again, with the figures' own names. The
// copy gnuplot runs here writes each figure to a name of its own beside it (gnuplot's
// `set output` would write through a link or over a file already at the name); the figures
// are renamed over their names once gnuplot succeeded, and removed if it failed.
void run_gnuplot(const fs::path& script, const std::string& text, const std::vector<fs::path>& figures) {
  write_file_atomically(script, text);
  std::string run_text = text;
  std::vector<std::pair<fs::path, fs::path>> drawn;  // {temporary, final}
  for (const auto& f : figures) {
    const std::string line = "set output " + gnuplot_string(abs_path(f)) + "\n";
    const fs::path tmp = temp_name_beside(f);
    const std::string tmp_line = "set output " + gnuplot_string(abs_path(tmp)) + "\n";
    for (auto at = run_text.find(line); at != std::string::npos; at = run_text.find(line, at + tmp_line.size()))
      run_text.replace(at, line.size(), tmp_line);
    drawn.emplace_back(tmp, f);
  }
  auto remove_figures = [&] {
    for (const auto& [tmp, f] : drawn) ::unlink(tmp.c_str());
  };
  fs::path runnable;
  try {
    runnable = write_temp_beside(script, run_text);
  } catch (...) {
    remove_figures();
    throw;
  }
  auto remove_all = [&] {
    ::unlink(runnable.c_str());
    remove_figures();
  };
  try {
    run_external_tool({gnuplot_command(), runnable.string()},
                      "install it with `apt-get install gnuplot-nox` (or point BLOCKSIM_GNUPLOT at it). "
                      "The results themselves are written.");
    for (const auto& [tmp, f] : drawn)
      if (something_at(tmp) && ::rename(tmp.c_str(), f.c_str()) != 0)
        throw std::runtime_error("cannot rename " + tmp.string() + " to " + f.string() + ": " + std::strerror(errno));
  } catch (...) {
    remove_all();
    throw;
  }
  remove_all();
}
}  // namespace

namespace {
// Ten colours that stay apart for eight and more curves (matplotlib's "tab10").
constexpr const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                                    "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
constexpr int kPaletteSize = 10;

// The gnuplot terminal for a figure file: PNG, SVG or PDF by its extension, `w` x `h` pixels
// (PDF: at 100 pixels per inch).
std::string terminal_for(const fs::path& file, int w, int h) {
  const std::string ext = file.extension().string();
  std::ostringstream t;
  if (ext == ".svg")
    t << "set terminal svg size " << w << "," << h
      << " enhanced font 'DejaVu Sans,10' linewidth 1.5 background '#ffffff'";
  else if (ext == ".pdf")
    t << "set terminal pdfcairo size " << w / 100.0 << "in," << h / 100.0
      << "in enhanced font 'DejaVu Sans,8' linewidth 1.5";
  else
    t << "set terminal pngcairo size " << w << "," << h << " enhanced font 'DejaVu Sans,10' linewidth 1.5";
  return t.str();
}

}  // namespace

std::vector<fs::path> make_comparison_plots(const Comparison& c, const fs::path& out_dir) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  // Data: one row per finished configuration; error over time, one column per configuration.
  std::ostringstream pts, eot;
  // With a reference solution the y axis is its significant correct digits (the Test Set
  // for IVP Solvers' work-precision diagram); otherwise the error against the reference run.
  const bool scd = !c.reference_source.empty();
  pts << "label,rhs_evals,wall_time," << (scd ? "scd" : "max_rel_error") << "\n";
  std::vector<std::string> plotted;  // labels of the rows written, in order
  for (const auto& r : c.rows)
    if (scd ? r.complete && std::isfinite(r.scd)
            : r.complete && r.max_rel_error > 0 && std::isfinite(r.max_rel_error)) {
      pts << r.label << "," << r.rhs_evals << "," << r.wall_time << "," << (scd ? r.scd : r.max_rel_error) << "\n";
      plotted.push_back(r.label);
    }
  eot << "t";
  for (const auto& r : c.rows) eot << "," << r.label;
  eot << "\n";
  for (std::size_t g = 0; g < c.grid.size(); ++g) {
    eot << c.grid[g];
    for (const auto& r : c.rows) {
      const double e = r.error_over_time[g];
      eot << ",";
      if (std::isfinite(e) && e > 0)
        eot << e;
      else
        eot << "NaN";
    }
    eot << "\n";
  }
  const fs::path points = out_dir / "work_precision.csv", errors = out_dir / "error_over_time.csv";
  write_file_atomically(points, pts.str());
  write_file_atomically(errors, eot.str());
  const fs::path wp = out_dir / "work_precision.png", et = out_dir / "error_over_time.png";
  std::ostringstream gp;
  gp << "set terminal pngcairo size 1300,480 enhanced font 'DejaVu Sans,10'\n"
     << "set datafile separator ','\nset grid\n"
     << (scd ? "set logscale x\nset offsets graph 0.15, graph 0.15, graph 0.3, graph 0.3\nset format x '10^{%L}'\n"
             : "set logscale xy\nset offsets graph 0.15, graph 0.15, graph 0.3, graph 0.3\nset format x '10^{%L}'\nset "
               "format y '10^{%L}'\n")
     << "set output " << gnuplot_string(abs_path(wp)) << "\n"
     << "set multiplot layout 1,2 title "
     << gnuplot_string(label_text("Work-precision: " + c.diagram + " (reference " + c.reference.label + ")")) << "\n"
     << "set xlabel 'RHS evaluations'\nset ylabel "
     << (scd ? "'significant correct digits at t_{final}'" : "'max relative error'") << "\n"
     << "set key outside right top\n";
  // One point per configuration with its own legend entry (no labels to overlap): the
  // colour is the solver family ("bdf", "adams", "rk4", ...), the point shape its index.
  std::vector<std::string> families;
  auto points_of = [&](int x_column, bool titles) {
    std::ostringstream pl;
    pl << "plot ";
    for (std::size_t i = 0; i < plotted.size(); ++i) {
      const std::string family = plotted[i].substr(0, plotted[i].find(':'));
      auto f = std::find(families.begin(), families.end(), family);
      if (f == families.end()) f = families.insert(families.end(), family);
      pl << (i ? ", " : "") << gnuplot_string(abs_path(points)) << " every ::" << i + 1 << "::" << i + 1 << " using "
         << x_column << ":4 with points pt " << (i % 13) + 1 << " ps 1.8 lw 2 lc rgb '"
         << kPalette[(f - families.begin()) % kPaletteSize] << "' "
         << (titles ? "title " + gnuplot_string(label_text(plotted[i])) : std::string("notitle"));
    }
    if (plotted.empty()) pl << "NaN notitle";
    return pl.str() + "\n";
  };
  gp << points_of(2, false) << "set xlabel 'integration wall time [s]'\n"
     << points_of(3, true) << "unset multiplot\nset output\n"
     << "set terminal pngcairo size 1100,500 enhanced font 'DejaVu Sans,10'\n"
     << "unset logscale x\nset logscale y\nset offsets 0, 0, 0, 0\nset format x '%g'\nset format y '10^{%L}'\nset key "
        "outside right top\n"
     << "set output " << gnuplot_string(abs_path(et)) << "\n"
     << "set title " << gnuplot_string(label_text("Error over time against " + c.reference.label)) << "\n"
     << "set xlabel 't [s]'\nset ylabel 'max relative error over the logged signals'\n"
     << "plot ";
  for (std::size_t i = 0; i < c.rows.size(); ++i)
    gp << (i ? ", " : "") << gnuplot_string(abs_path(errors)) << " every ::1 using 1:" << i + 2
       << " with lines lw 1.5 lc rgb '" << kPalette[i % kPaletteSize] << "' dt " << (i / kPaletteSize) % 5 + 1
       << " title " << gnuplot_string(label_text(c.rows[i].label + (c.rows[i].complete ? "" : " (failed)")));
  gp << "\nset output\n";
  const fs::path script = out_dir / "compare.gp";
  run_gnuplot(script, gp.str(), {wp, et});
  return {wp, et};
}

json default_plots(const std::vector<std::string>& columns) {
  // Columns "block.port[i]" grouped by port, in the order logged; six panels per figure.
  std::vector<std::pair<std::string, std::vector<std::string>>> ports;
  for (const auto& c : columns) {
    if (c == "t" || c == "time") continue;
    const auto br = c.rfind('[');
    const std::string port = br == std::string::npos ? c : c.substr(0, br);
    if (ports.empty() || ports.back().first != port) ports.push_back({port, {}});
    ports.back().second.push_back(c);
  }
  json plots = json::array();
  const std::size_t per_figure = 6;
  for (std::size_t i = 0; i < ports.size(); i += per_figure) {
    json panels = json::array();
    for (std::size_t k = i; k < std::min(ports.size(), i + per_figure); ++k) {
      json series = json::array();
      for (const auto& c : ports[k].second) series.push_back({{"signal", c}, {"label", c}});
      panels.push_back({{"ylabel", ports[k].first}, {"series", series}});
    }
    const std::size_t n = i / per_figure + 1;
    plots.push_back(
        {{"file", n == 1 ? std::string("signals.png") : "signals_" + std::to_string(n) + ".png"},
         {"title", "Logged signals" + (ports.size() > per_figure ? " (" + std::to_string(n) + ")" : std::string())},
         {"panels", panels}});
  }
  return plots;
}

std::vector<fs::path> make_plots(const json& plots, const std::vector<PlotRun>& runs, const fs::path& out_dir) {
  std::vector<fs::path> made;
  if (!plots.is_array() || plots.empty() || runs.empty()) return made;
  std::vector<std::vector<std::string>> headers;
  for (const auto& r : runs) headers.push_back(csv_columns(r.dir / "signals.csv"));
  std::error_code ec;
  fs::create_directories(out_dir, ec);

  // Every path in the script is absolute: `gnuplot plots.gp` works from any folder.
  std::ostringstream gp;
  gp << "# Written by blocksim; run it from anywhere with: gnuplot " << gnuplot_string(abs_path(out_dir / "plots.gp"))
     << "\n"
     << "set datafile separator ','\nset grid\nset key outside right top\nset format y '%.3g'\n";
  for (const auto& f : plots) {
    const auto& panels = f["panels"];
    const fs::path file = out_dir / f["file"].get<std::string>();
    gp << terminal_for(file, 1100, 120 + 300 * static_cast<int>(panels.size())) << "\n";
    gp << "set output " << gnuplot_string(abs_path(file)) << "\n";
    gp << "set multiplot layout " << panels.size() << ",1 title "
       << gnuplot_string(label_text(f.value("title", std::string()))) << " font ',12'\n";
    // Run r's column (1-based) of a signal: by its name, or inside a subsystem
    // ("controller/saturation.y[0]" for "saturation.y[0]"), so runs of flat and
    // hierarchical diagrams overlay; 0 when the run did not log it.
    auto column_of = [&](std::size_t r, const std::string& sig) {
      const auto& h = headers[r];
      std::size_t col = 0;
      for (std::size_t c = 0; c < h.size(); ++c)
        if (h[c] == sig) col = c + 1;
      for (std::size_t c = 0; c < h.size() && col == 0; ++c)
        if (h[c].size() > sig.size() && h[c].ends_with("/" + sig)) col = c + 1;
      return col;
    };
    for (const auto& pan : panels) {
      const bool log_y = pan.value("log_y", false);
      const std::string ylabel = pan.value("ylabel", std::string());
      // An XY panel ("x": a logged column) draws its series against that column.
      const std::string x_signal = pan.value("x", std::string());
      gp << "set xlabel "
         << (x_signal.empty() ? std::string("'t [s]'") : gnuplot_string(label_text(pan.value("xlabel", x_signal))))
         << "\nset ylabel " << gnuplot_string(label_text(log_y && !ylabel.empty() ? "|" + ylabel + "|" : ylabel))
         << "\n";
      if (log_y)
        gp << "set logscale y\nset format y '10^{%L}'\n";
      else
        gp << "unset logscale y\nset format y '%.3g'\n";
      if (pan.contains("yrange"))
        gp << "set yrange [" << pan["yrange"][0].get<double>() << ":" << pan["yrange"][1].get<double>() << "]\n";
      else
        gp << "set autoscale y\n";
      const double skip = pan.value("skip_until", -1e300);
      // One run: a colour per series. Several: a colour per run (the palette) and a dash
      // pattern per series. A series with "dashed" is dashed either way.
      gp << "plot ";
      int k = 0;
      bool first = true;
      for (const auto& ser : pan["series"]) {
        const std::string sig = ser["signal"].get<std::string>();
        for (std::size_t r = 0; r < runs.size(); ++r) {
          const std::size_t col = column_of(r, sig);
          const std::size_t x_col = x_signal.empty() ? 1 : column_of(r, x_signal);
          if (col == 0 || x_col == 0) continue;  // not logged in this run
          std::string label = ser.value("label", sig);
          if (log_y) label = "|" + label + "|";
          if (!runs[r].label.empty()) label += " " + runs[r].label;
          const int colour = runs.size() > 1 ? static_cast<int>(r) : k;
          const int dash = ser.value("dashed", false) ? 2 : (runs.size() > 1 ? k % 5 + 1 : 1);
          const std::string value = log_y ? "abs($" + std::to_string(col) + ")" : "$" + std::to_string(col);
          if (!first) gp << ", \\\n     ";
          first = false;
          gp << gnuplot_string(abs_path(runs[r].dir / "signals.csv")) << " every ::1 using " << x_col
             << ":($1 >= " << fmt_number(skip) << (log_y ? " && $" + std::to_string(col) + " != 0" : std::string())
             << " ? " << value << " : NaN) with lines lc rgb '" << kPalette[colour % kPaletteSize] << "' dt " << dash
             << (ser.value("dashed", false) ? " lw 2" : "") << " title " << gnuplot_string(label_text(label));
        }
        ++k;
      }
      gp << "\n";
    }
    gp << "unset multiplot\nset output\n";
    made.push_back(file);
  }

  const fs::path script = out_dir / "plots.gp";
  run_gnuplot(script, gp.str(), made);
  return made;
}

}  // namespace blocksim

namespace blocksim {

fs::path make_bode_plot(const fs::path& csv, const std::vector<std::string>& pairs, const fs::path& out_dir) {
  fs::path png = out_dir / "bode.png";  // returned: not const, so it moves
  const fs::path script = out_dir / "bode.gp";
  std::ostringstream gp;
  gp << "# Written by blocksim; run it from anywhere with: gnuplot " << gnuplot_string(abs_path(script)) << "\n"
     << "set datafile separator ','\nset grid\nset key outside right top\nset logscale x\nset format x '10^{%L}'\n"
     << terminal_for(png, 1100, 760) << "\nset output " << gnuplot_string(abs_path(png)) << "\n"
     << "set multiplot layout 2,1 title 'Frequency response' font ',12'\n";
  for (int part = 0; part < 2; ++part) {
    gp << "set ylabel " << (part == 0 ? "'magnitude [dB]'" : "'phase [deg]'") << "\n"
       << (part == 0 ? "unset xlabel\n" : "set xlabel '{/Symbol w} [rad/s]'\n") << "plot ";
    for (std::size_t i = 0; i < pairs.size(); ++i)
      gp << (i ? ", " : "") << gnuplot_string(abs_path(csv)) << " every ::1 using 1:" << 2 + 2 * i + part
         << " with lines lw 1.5 lc rgb '" << kPalette[i % kPaletteSize] << "' title "
         << gnuplot_string(label_text(pairs[i]));
    gp << "\n";
  }
  gp << "unset multiplot\nset output\n";
  run_gnuplot(script, gp.str(), {png});
  return png;
}

namespace {

// A name as part of a file name: letters, digits, '-' and '_' kept, the rest '_'.
std::string file_part(const std::string& s) {
  std::string f;
  for (char c : s) f += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  return f;
}

double field_number(const std::string& f) {
  if (f.empty()) return std::nan("");
  return std::strtod(f.c_str(), nullptr);
}

// The position of a summary field among a grid axis's values (the axis's size when it is
// none of them): its text for a text axis, its number otherwise.
std::size_t axis_position(const SweepAxis& a, const std::string& f) {
  if (a.text()) return static_cast<std::size_t>(std::find(a.labels.begin(), a.labels.end(), f) - a.labels.begin());
  return static_cast<std::size_t>(std::find(a.values.begin(), a.values.end(), field_number(f)) - a.values.begin());
}

}  // namespace

namespace {

std::string number17(double v) { return (std::ostringstream() << std::setprecision(17) << v).str(); }

// The plots of a sweep folder, written into one gnuplot script: each metric against each
// grid axis, and a histogram of each metric when there are random axes.
class SweepPlotter {
 public:
  SweepPlotter(const fs::path& dir, const SweepSpec& spec)
      : spec_(spec),
        t_(read_summary_table(dir / "summary.csv")),
        pdir_(dir / "plots"),
        script_(pdir_ / "sweep_plots.gp"),
        success_(t_.column("success")) {
    fs::create_directories(pdir_);
    // The metrics, each with its columns (one per element: a panel each).
    for (int c = t_.column("events") + 1; c < static_cast<int>(t_.columns.size()); ++c) {
      const std::string& col = t_.columns[static_cast<std::size_t>(c)];
      const std::string name = col.substr(0, col.find('['));
      if (metrics_.empty() || metrics_.back().name != name) metrics_.push_back({name, {}});
      metrics_.back().cols.push_back(c);
    }
    gp_ << "# Written by blocksim; run it from anywhere with: gnuplot " << gnuplot_string(abs_path(script_)) << "\n"
        << "set datafile separator ','\nset grid\nset key outside right top\nset datafile missing ''\nset format y "
           "'%.3g'\n";
  }

  std::vector<fs::path> write() {
    // Each metric against each grid axis with more than one value.
    for (std::size_t a = 0; a < spec_.grid.size(); ++a)
      if (spec_.grid[a].values.size() > 1) grid_axes_.push_back(static_cast<int>(a));
    for (int x : grid_axes_)
      for (const Metric& m : metrics_) plot_against(m, x);
    if (!spec_.random.empty())
      for (const Metric& m : metrics_) plot_histogram(m);
    if (figures_.empty())
      write_file_atomically(script_, gp_.str());
    else
      run_gnuplot(script_, gp_.str(), figures_);
    return figures_;
  }

 private:
  struct Metric {
    std::string name;
    std::vector<int> cols;
  };
  bool ok(const std::vector<std::string>& r) const {
    return success_ >= 0 && r[static_cast<std::size_t>(success_)] == "1";
  }
  void begin_figure(const fs::path& png, const Metric& m, const std::string& title) {
    const int panels = static_cast<int>(m.cols.size());
    gp_ << terminal_for(png, 900, 120 + 300 * panels) << "\nset output " << gnuplot_string(abs_path(png)) << "\n"
        << "set multiplot layout " << panels << ",1 title " << gnuplot_string(label_text(title)) << " font ',12'\n";
  }
  // Metric m against grid axis x: the largest value over the other axes and samples, one
  // line per value of a second grid axis.
  void plot_against(const Metric& m, int x);
  void plot_histogram(const Metric& m);

  const SweepSpec& spec_;
  const SummaryTable t_;
  const fs::path pdir_, script_;
  const int success_;
  std::vector<Metric> metrics_;
  std::vector<int> grid_axes_;
  std::vector<fs::path> figures_;
  std::ostringstream gp_;
};

void SweepPlotter::plot_against(const Metric& m, int x) {
  const SweepSpec& spec = spec_;
  const SummaryTable& t = t_;
  const fs::path& pdir = pdir_;
  std::ostringstream& gp = gp_;
  const SweepAxis& xa = spec.grid[static_cast<std::size_t>(x)];
  const int xcol = t.column(xa.name);
  int line_axis = -1;
  for (int a : grid_axes_)
    if (a != x) {
      line_axis = a;
      break;
    }
  const int lcol = line_axis >= 0 ? t.column(spec.grid[static_cast<std::size_t>(line_axis)].name) : -1;
  const SweepAxis* la = line_axis >= 0 ? &spec.grid[static_cast<std::size_t>(line_axis)] : nullptr;
  // x: the axis's values, or the positions 0, 1, ... of a text axis's values (labelled tics).
  const std::vector<double>& xs = xa.values;
  const std::size_t lines = la ? la->values.size() : 1;
  const bool others = spec.grid.size() > (line_axis >= 0 ? 2u : 1u) || spec.samples > 1;
  // worst[element][x][line]: the value largest in magnitude over everything else
  std::vector<std::vector<std::vector<double>>> worst(
      m.cols.size(), std::vector<std::vector<double>>(xs.size(), std::vector<double>(lines, std::nan(""))));
  std::vector<long> failed(xs.size(), 0);  // failed runs at each x (they have no metrics)
  for (const auto& r : t.rows) {
    const std::size_t xi = axis_position(xa, r[static_cast<std::size_t>(xcol)]);
    const std::size_t li = la ? axis_position(*la, r[static_cast<std::size_t>(lcol)]) : 0;
    if (xi >= xs.size() || li >= lines) continue;
    if (!ok(r)) {
      ++failed[xi];
      continue;
    }
    for (std::size_t e = 0; e < m.cols.size(); ++e) {
      const double v = field_number(r[static_cast<std::size_t>(m.cols[e])]);
      double& w = worst[e][xi][li];
      if (!std::isnan(v) && (std::isnan(w) || std::abs(v) > std::abs(w))) w = v;  // the largest in magnitude
    }
  }
  const std::string base = "sweep_" + file_part(m.name) + "_vs_" + file_part(xa.name);
  const fs::path data = pdir / (base + ".csv"), png = pdir / (base + ".png");
  std::ostringstream d;  // x, then per element the lines' values, then the failed runs
  for (std::size_t i = 0; i < xs.size(); ++i) {
    d << number17(xs[i]);
    for (const auto& el : worst)
      for (double w : el[i]) d << "," << (std::isnan(w) ? std::string() : number17(w));
    d << "," << failed[i] << "\n";
  }
  // Failed runs are marked where they are: a red label at their x, near each panel's foot.
  std::ostringstream marks;
  long failed_total = 0;
  for (std::size_t i = 0; i < xs.size(); ++i)
    if (failed[i] > 0) {
      failed_total += failed[i];
      marks << "set label " << gnuplot_string("x " + std::to_string(failed[i]) + " failed") << " at first "
            << number17(xs[i]) << ", graph 0.06 center textcolor rgb '#d62728' front\n";
    }
  write_file_atomically(data, d.str());
  begin_figure(png, m,
               m.name + " against " + xa.name +
                   (others ? " (largest in magnitude over the other axes and samples)" : "") +
                   (failed_total > 0 ? ", " + std::to_string(failed_total) + " failed run(s) marked" : ""));
  // Every grid value on the axis, those of failed runs too (autoscaling sees only the data);
  // a text axis's values as the tics at their positions.
  const auto [x_lo, x_hi] = std::minmax_element(xs.begin(), xs.end());
  if (xa.text()) {
    gp << "set xrange [-0.5:" << number17(static_cast<double>(xs.size()) - 0.5) << "]\nset xtics (";
    for (std::size_t i = 0; i < xs.size(); ++i)
      gp << (i ? ", " : "") << gnuplot_string(label_text(xa.labels[i])) << " " << i;
    gp << ")\n";
  } else if (*x_lo < *x_hi) {
    const double pad = 0.04 * (*x_hi - *x_lo);
    gp << "set xrange [" << number17(*x_lo - pad) << ":" << number17(*x_hi + pad) << "]\n";
  }
  for (std::size_t e = 0; e < m.cols.size(); ++e) {
    const std::string& col = t.columns[static_cast<std::size_t>(m.cols[e])];
    gp << marks.str()
       << (e + 1 == m.cols.size() ? "set xlabel " + gnuplot_string(label_text(xa.name)) : std::string("unset xlabel"))
       << "\nset ylabel " << gnuplot_string(label_text(col)) << "\nplot ";
    for (std::size_t l = 0; l < lines; ++l)
      gp << (l ? ", " : "") << gnuplot_string(abs_path(data)) << " using 1:" << 2 + e * lines + l
         << " with linespoints lw 1.5 pt 7 lc rgb '" << kPalette[l % kPaletteSize] << "' dt "
         << (l / kPaletteSize) % 5 + 1 << " title "
         << gnuplot_string(
                la && e == 0 ? label_text(la->name + " = " +
                                          (la->text() ? la->labels[l] : (std::ostringstream() << la->values[l]).str()))
                             : std::string());
    gp << "\nunset label\n";
  }
  gp << "unset multiplot\nset output\nset autoscale x\n" << (xa.text() ? "set xtics autofreq\n" : "");
  figures_.push_back(png);
}

void SweepPlotter::plot_histogram(const Metric& m) {
  const SummaryTable& t = t_;
  const fs::path& pdir = pdir_;
  std::ostringstream& gp = gp_;
  const std::string base = "sweep_" + file_part(m.name) + "_histogram";
  const fs::path png = pdir / (base + ".png");
  std::ostringstream panels;
  long failed = 0;
  for (const auto& r : t.rows) failed += ok(r) ? 0 : 1;
  for (std::size_t e = 0; e < m.cols.size(); ++e) {
    std::vector<double> v;
    for (const auto& r : t.rows)
      if (ok(r)) {
        const double x = field_number(r[static_cast<std::size_t>(m.cols[e])]);
        if (std::isfinite(x)) v.push_back(x);
      }
    const std::string& col = t.columns[static_cast<std::size_t>(m.cols[e])];
    if (v.empty()) {
      panels << "set title " << gnuplot_string(label_text(col + ": no finite value"))
             << "\nplot NaN notitle\nunset title\n";
      continue;
    }
    const auto [lo_it, hi_it] = std::minmax_element(v.begin(), v.end());
    const double lo = *lo_it, hi = *hi_it;
    const int bins = std::clamp(static_cast<int>(std::sqrt(static_cast<double>(v.size()))), 1, 40);
    const double width = hi > lo ? (hi - lo) / bins : 1.0;
    std::vector<long> count(static_cast<std::size_t>(bins), 0);
    for (double x : v) ++count[static_cast<std::size_t>(std::min(bins - 1, static_cast<int>((x - lo) / width)))];
    const fs::path data = pdir / (base + (m.cols.size() > 1 ? "_" + std::to_string(e) : std::string()) + ".csv");
    std::ostringstream d;
    for (int b = 0; b < bins; ++b)
      d << number17(lo + (b + 0.5) * width) << "," << count[static_cast<std::size_t>(b)] << "\n";
    write_file_atomically(data, d.str());
    panels << "set xlabel " << gnuplot_string(label_text(col)) << "\nset ylabel 'runs'\nset style fill solid 0.6\n"
           << "set boxwidth " << number17(width * 0.9) << "\nplot " << gnuplot_string(abs_path(data))
           << " using 1:2 with boxes lc rgb '" << kPalette[0] << "' notitle\n";
  }
  begin_figure(png, m,
               m.name + " over " + std::to_string(t.rows.size() - static_cast<std::size_t>(failed)) + " runs" +
                   (failed > 0 ? " (" + std::to_string(failed) + " failed, without a value)" : ""));
  gp << panels.str() << "unset multiplot\nset output\nset style fill empty\n";
  figures_.push_back(png);
}

}  // namespace

std::vector<fs::path> make_sweep_plots(const fs::path& dir, const SweepSpec& spec) {
  return SweepPlotter(dir, spec).write();
}

}  // namespace blocksim
