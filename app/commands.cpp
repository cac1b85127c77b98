#include "app/commands.hpp"

#include <CLI/CLI.hpp>

#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <set>
#include <sstream>

#include <unistd.h>

#include "app/draw.hpp"
#include "app/external_tool.hpp"
#include "app/plot.hpp"
#include "framework/analysis/stability.hpp"
#include "app/sweep_command.hpp"
#include "blocks/standard_blocks.hpp"
#include "framework/solve/discrete_block.hpp"
#include "framework/solve/sample_times.hpp"
#include "framework/analysis/comparison.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/loader/overrides.hpp"
#include "framework/core/file_digest.hpp"
#include "framework/solve/jacobian.hpp"
#include "framework/analysis/jacobian_check.hpp"
#include "framework/analysis/linearize.hpp"
#include "framework/core/plugin.hpp"
#include "framework/analysis/stiffness.hpp"
#include "framework/analysis/linear_model_files.hpp"
#include "framework/output/progress_sink.hpp"
#include "framework/output/results_folder.hpp"
#include "framework/loader/schema.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// The first option value of the parsed command that is a number but not a finite one
// ("nan", "inf", "-inf", "1e999"), as a message naming the option; "" when there is none.
// No option of blocksim's takes a non-finite number, and a NaN passes every range check
// (each comparison with it is false), so they are refused here, once for every option.
std::string non_finite_option(const CLI::App& app) {
  std::vector<const CLI::App*> apps = {&app};
  for (const CLI::App* sc : app.get_subcommands()) apps.push_back(sc);
  for (const CLI::App* a : apps)
    for (const CLI::Option* o : a->get_options()) {
      if (o->count() == 0 || o->get_name() == "--set") continue;  // --set NAME=VALUE: checked with the diagram
      for (const std::string& r : o->results()) {
        std::stringstream ss(r);
        for (std::string v; std::getline(ss, v, ',');) {
          while (!v.empty() && std::isspace(static_cast<unsigned char>(v.front()))) v.erase(v.begin());
          while (!v.empty() && std::isspace(static_cast<unsigned char>(v.back()))) v.pop_back();
          if (v.empty()) continue;
          char* end = nullptr;
          const double d = std::strtod(v.c_str(), &end);
          if (end == v.c_str() + v.size() && !std::isfinite(d))
            return o->get_name() + ": must be a finite number, got " + safe_snippet(v, 40);
        }
      }
    }
  return "";
}

std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

// Command-line overrides of the diagram's "simulation" settings.
struct Overrides {
  std::optional<std::string> solver, jacobian, linear_solver;
  std::optional<double> rtol, atol, t_start, t_final, dt, max_step, initial_step, output_interval, state_limit;
  std::optional<std::string> max_steps_text;  // parsed in apply(): CLI11 would clamp out-of-range values

  void add_to(CLI::App& app) {
    app.add_option("--solver", solver, "bdf | adams | dirk | erk | rk4 | euler, optionally with options as compare takes them: "
                                       "dirk:table=KVAERNO_4_2_3, erk:table=VERNER_8_5_6 (overrides the diagram)");
    app.add_option("--rtol", rtol, "relative tolerance (bdf, adams)");
    app.add_option("--atol", atol, "absolute tolerance (bdf, adams)");
    app.add_option("--t-start", t_start, "start time [s]");
    app.add_option("--t-final", t_final, "final time [s]");
    app.add_option("--dt", dt, "step size of rk4 and euler [s]");
    app.add_option("--max-step", max_step, "largest step bdf/adams may take [s] (0: no limit)");
    app.add_option("--initial-step", initial_step, "first step of bdf/adams [s] (0: automatic)");
    app.add_option("--max-steps", max_steps_text, "internal CVODE steps allowed in the whole run (default 1e5 per simulated second, at least 5e5, at most 2e7)");
    app.add_option("--output-interval", output_interval, "time between logged rows [s]");
    app.add_option("--state-limit", state_limit, "stop as diverging when |state| exceeds this");
    app.add_option("--jacobian", jacobian, "bdf's Jacobian: analytic (assembled from the blocks' partial derivatives; the default) | dq (CVODE differences the whole system)");
    app.add_option("--linear-solver", linear_solver, "bdf's linear solver: auto (KLU for large sparse diagrams; the default) | dense | klu");
  }

  // Applies the overrides; problems are reported as "--option".
  void apply(SimulationSettings& s, Diagnostics& diags) const {
    std::optional<long> max_steps;
    if (max_steps_text) {
      long v = 0;
      const char* b = max_steps_text->data();
      const char* e = b + max_steps_text->size();
      const auto [end, ec] = std::from_chars(b, e, v);
      if (ec == std::errc::result_out_of_range || (ec == std::errc() && end == e && v <= 0)) {
        diags.error("--max-steps", "max_steps must be a whole number from 1 to " +
                                       std::to_string(std::numeric_limits<long>::max()) + ", got " + *max_steps_text);
        return;
      }
      if (ec != std::errc() || end != e) {
        diags.error("--max-steps", "max_steps must be a whole number, got \"" + *max_steps_text + "\"");
        return;
      }
      max_steps = v;
    }
    if (t_start) s.t_start = *t_start;
    if (t_final) s.t_final = *t_final;
    if (solver) {
      // "dirk:table=KVAERNO_4_2_3", "bdf:rtol=1e-8": a configuration as compare takes it,
      // over the run's span.
      if (solver->find(':') != std::string::npos) s.solver = parse_solver_config(*solver, s, "--solver").settings;
      else s.solver.method = *solver;
    }
    if (rtol) s.solver.rtol = *rtol;
    if (atol) set_atol(s, *atol);
    if (dt) s.solver.dt = *dt;
    if (max_step) s.solver.max_step = *max_step;
    if (initial_step) s.solver.initial_step = *initial_step;
    if (output_interval) {
      s.output_interval = *output_interval;
      s.output_times.clear();  // the interval asked for replaces the diagram's instants
    }
    if (max_steps) s.solver.max_steps = *max_steps;
    if (state_limit) s.state_limit = *state_limit;
    if (jacobian) s.solver.jacobian = *jacobian;
    if (linear_solver) s.solver.linear_solver = *linear_solver;
    Diagnostics d;
    check_simulation_settings(s, "", d);
    for (const auto& item : d.items()) {
      // "/rtol" -> "--rtol" when it came from the command line, else keep the diagram path.
      std::string key = item.path.substr(1);
      std::replace(key.begin(), key.end(), '_', '-');
      const bool from_cli = (key == "solver" && solver) || (key == "rtol" && rtol) ||
                            (key == "atol" && atol) || (key == "t-final" && (t_final || t_start)) ||
                            (key == "t-start" && t_start) ||
                            (key == "dt" && dt) || (key == "max-step" && max_step) ||
                            (key == "initial-step" && initial_step) ||
                            (key == "output-interval" && output_interval) ||
                            (key == "max-steps" && max_steps) ||
                            (key == "state-limit" && state_limit) || (key == "jacobian" && jacobian) ||
                            (key == "linear-solver" && (linear_solver || jacobian));
      diags.error(from_cli ? "--" + key : "/simulation" + item.path, item.message);
    }
  }
};

void print_type_entries(const json& all, bool as_json, std::ostream& out);

void print_block_types(const BlockRegistry& reg, const std::string& only, bool as_json,
                       std::ostream& out) {
  json all = json::array();
  for (const BlockType* t : reg.types()) {
    if (!only.empty() && t->name != only) continue;
    json j = {{"type", t->name}, {"description", t->description}, {"origin", t->origin}};
    json params = json::array();
    for (const auto& p : t->params) {
      json pj = {{"name", p.name}, {"type", p.describe_type()}, {"description", p.description},
                 {"schema", param_schema(p)}};
      pj["default"] = p.default_value ? *p.default_value : json(nullptr);
      if (!p.computed_default.empty()) pj["computed_default"] = p.computed_default;
      pj["required"] = p.required();
      params.push_back(pj);
    }
    j["params"] = params;
    // Ports with their sizes for the default parameters.
    json inputs = json::array(), outputs = json::array();
    int states = 0;
    try {
      auto blk = t->make(Params::defaults(t->params));
      for (int i = 0; i < blk->num_inputs(); ++i) {
        const auto& p = blk->input_port(i);
        inputs.push_back({{"name", p.name}, {"size", p.size}, {"size_rule", p.doc},
                          {"optional", p.optional}});
      }
      for (int i = 0; i < blk->num_outputs(); ++i) {
        const auto& p = blk->output_port(i);
        json ft = json::array();
        for (int k : p.feedthrough) ft.push_back(blk->input_port(k).name);
        outputs.push_back({{"name", p.name}, {"size", p.size}, {"size_rule", p.doc},
                           {"feedthrough", ft}});
      }
      states = blk->num_states();
    } catch (const std::exception& e) {
      j["note"] = std::string("ports depend on required parameters: ") + e.what();
    }
    j["inputs"] = inputs;
    j["outputs"] = outputs;
    // null: the block cannot be built without its required parameters (the note says why).
    j["states_with_defaults"] = j.contains("note") ? json(nullptr) : json(states);
    all.push_back(j);
  }
  print_type_entries(all, as_json, out);
}

// A subsystem file described like a block type: its exposed inputs and outputs with the
// sizes of the inner ports they stand for, its exposed parameters with the inner block's
// value (or default), type and description.
json describe_subsystem(const DiagramForDrawing& d, const BlockRegistry& reg) {
  const DiagramSpec& spec = d.spec;
  json j = {{"type", spec.file}, {"description", spec.description}, {"origin", "subsystem file " + spec.file}};
  auto size_of = [&](const std::string& ref, bool output) {  // 0: no such port
    std::string bn, pn;
    if (!split_port_ref(ref, bn, pn)) return 0;
    for (std::size_t b = 0; b < d.wiring.names.size(); ++b) {
      if (d.wiring.names[b] != bn) continue;
      const Block& blk = *d.wiring.blocks[b];
      const int i = output ? blk.find_output(pn) : blk.find_input(pn);
      if (i >= 0) return output ? blk.output_port(i).size : blk.input_port(i).size;
    }
    return 0;
  };
  auto joined = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s;
  };
  json inputs = json::array(), outputs = json::array(), params = json::array();
  for (const auto& [name, ex] : spec.interface_inputs) {
    const int size = ex.targets.empty() ? 0 : size_of(ex.targets.front(), false);
    std::string rule = "feeds " + joined(ex.targets);
    if (!ex.default_source.empty()) rule += "; from " + ex.default_source + " when unconnected";
    inputs.push_back({{"name", name}, {"size", size}, {"size_rule", rule}, {"optional", !ex.default_source.empty()}});
  }
  for (const auto& [name, ex] : spec.interface_outputs) {
    outputs.push_back({{"name", name}, {"size", size_of(ex.targets.front(), true)}, {"size_rule", "from " + ex.targets.front()}});
  }
  for (const auto& [name, ex] : spec.interface_params) {
    json pj = {{"name", name}, {"type", "?"}, {"description", "sets " + joined(ex.targets)}, {"required", false}};
    std::string bn, pn;
    if (!ex.targets.empty() && split_port_ref(ex.targets.front(), bn, pn)) {
      for (const auto& b : spec.blocks) {
        if (b.name != bn) continue;
        if (const BlockType* t = reg.find(b.type))
          for (const auto& ps : t->params)
            if (ps.name == pn) {
              pj["type"] = ps.describe_type();
              pj["description"] = ps.description + " (sets " + joined(ex.targets) + ")";
              pj["default"] = ps.default_value ? *ps.default_value : json(nullptr);
            }
        if (auto v = b.params.find(pn); v != b.params.end()) pj["default"] = *v;
      }
    }
    if (!pj.contains("default")) pj["default"] = nullptr;
    params.push_back(pj);
  }
  int states = 0;
  for (const auto& b : d.wiring.blocks) states += b->num_states();
  j["params"] = params;
  j["inputs"] = inputs;
  j["outputs"] = outputs;
  j["states_with_defaults"] = states;
  return j;
}

void print_type_entries(const json& all, bool as_json, std::ostream& out) {
  if (as_json) {
    out << all.dump(2) << "\n";
    return;
  }
  for (const auto& j : all) {
    out << j["type"].get<std::string>() << " -- " << j["description"].get<std::string>() << "\n";
    if (j["origin"] != "built-in") out << "  from: " << j["origin"].get<std::string>() << "\n";
    auto ports = [&](const char* title, const json& list) {
      if (list.empty()) return;
      out << "  " << title << ":\n";
      for (const auto& p : list) {
        out << "    " << std::left << std::setw(12) << p["name"].get<std::string>() << " size "
            << p["size"].get<int>();
        if (!p["size_rule"].get<std::string>().empty())
          out << " (" << p["size_rule"].get<std::string>() << ")";
        if (p.contains("optional") && p["optional"].get<bool>() && p["size_rule"].get<std::string>().find("when unconnected") == std::string::npos)
          out << ", optional (zeros if unconnected)";
        if (p.contains("feedthrough")) {
          std::string ft;
          for (const auto& f : p["feedthrough"]) ft += (ft.empty() ? "" : ", ") + f.get<std::string>();
          out << (ft.empty() ? ", no feedthrough" : ", feedthrough from " + ft);
        }
        out << "\n";
      }
    };
    ports("inputs", j["inputs"]);
    ports("outputs", j["outputs"]);
    if (j["states_with_defaults"].is_null())
      out << "  states: set by its parameters\n";
    else
      out << "  states: " << j["states_with_defaults"].get<int>() << " (with default parameters)\n";
    if (!j["params"].empty()) out << "  params:\n";
    for (const auto& p : j["params"]) {
      out << "    " << std::left << std::setw(12) << p["name"].get<std::string>() << " "
          << p["type"].get<std::string>() << ", "
          << (p["required"].get<bool>()      ? std::string("required")
              : p.contains("computed_default") ? "default " + p["computed_default"].get<std::string>()
                                                 : "default " + p["default"].dump())
          << ": " << p["description"].get<std::string>() << "\n";
    }
    out << "\n";
  }
}

std::string summary_line(const SimulationResult& r) {
  std::ostringstream os;
  os << (r.complete ? "complete" : "INCOMPLETE") << ", t = " << r.t_reached
     << ", steps = " << r.stats.steps << ", rhs evals = " << r.rhs_evals
     << ", jac evals = " << r.stats.jac_evals << ", wall = " << std::setprecision(3)
     << r.wall_time << " s";
  return os.str();
}

}  // namespace

namespace {
// Forwards what is written to another stream with control characters escaped ("\x1b"):
// names and keys from a diagram reach the messages, and an ESC or BEL from there must not
// act on the user's terminal. Newline, tab and carriage return (the progress line) pass.
class EscapingBuf final : public std::streambuf {
 public:
  explicit EscapingBuf(std::ostream& to) : to_(to) {}

 protected:
  int_type overflow(int_type c) override {
    if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
    put(traits_type::to_char_type(c));
    return c;
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    for (std::streamsize i = 0; i < n; ++i) put(s[i]);
    return n;
  }
  int sync() override {
    to_.flush();
    return to_ ? 0 : -1;
  }

 private:
  void put(char ch) {
    const auto u = static_cast<unsigned char>(ch);
    if ((u < 0x20 && ch != '\n' && ch != '\t' && ch != '\r') || u == 0x7f) {
      static const char* const hex = "0123456789abcdef";
      const char esc[4] = {'\\', 'x', hex[u >> 4], hex[u & 15]};
      to_.write(esc, 4);
    } else {
      to_.put(ch);
    }
  }
  std::ostream& to_;
};

int blocksim_command(int argc, const char* const* argv, std::ostream& out, std::ostream& err,
                     const StopSource* stop_source);
}  // namespace

int blocksim_main(int argc, const char* const* argv, std::ostream& out, std::ostream& raw_err,
                  const StopSource* stop_source) {
  EscapingBuf buf(raw_err);
  std::ostream err(&buf);
  // gnuplot and dot are stopped with the run (external_tool.hpp).
  set_external_tool_stop(stop_source ? stop_source->flag() : nullptr);
  const int rc = blocksim_command(argc, argv, out, err, stop_source);
  set_external_tool_stop(nullptr);
  err.flush();
  return rc;
}

namespace {
int blocksim_command(int argc, const char* const* argv, std::ostream& out, std::ostream& err,
                     const StopSource* stop_source) {
  const StopToken stop = stop_source ? StopToken(*stop_source) : StopToken();
  CLI::App app{"blocksim: block-diagram simulation with SUNDIALS CVODE\n"
               "Diagrams are JSON files (see README.md, \"Diagram format\").",
               "blocksim"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("blocksim ") + BLOCKSIM_VERSION);

  std::vector<std::string> plugins, include_paths;
  auto add_plugin_option = [&](CLI::App* sub) {
    sub->add_option("--plugin", plugins, "load block types from this shared library file (repeatable)")
        ->allow_extra_args(false);  // one path per --plugin: a positional after it stays positional
    sub->add_option("--include-path,-I", include_paths,
                    "a folder subsystem files may also come from (repeatable; default: only the diagram's folder)")
        ->allow_extra_args(false);
  };

  std::vector<std::string> sets;
  auto add_set_option = [&](CLI::App* sub) {
    sub->add_option("--set", sets,
                    "NAME=VALUE: replace a value of the diagram (repeatable): block.param, instance.param, "
                    "instance/block.param, simulation.key; VALUE is JSON ([0.1,0], 2e6) or else a string")
        ->allow_extra_args(false);
  };

  // run
  auto* run = app.add_subcommand("run", "simulate a diagram, write its signals (CSV, HDF5, MAT) and stats.json");
  std::string run_file, out_dir;
  bool quiet = false, plot = false, progress = false;
  std::vector<std::string> run_formats, run_logs;
  std::optional<std::string> run_every, run_compression;
  Overrides ov;
  run->add_option("diagram", run_file, "diagram JSON file")->required();
  run->add_option("--out,-o", out_dir, "results folder (default results/<diagram file name without .json>)");
  run->add_option("--format,-f", run_formats,
                  "result files: csv (signals.csv), hdf5 (signals.h5), mat (signals.mat); several with commas "
                  "(default: the diagram's output.format, else csv)")
      ->delimiter(',')
      ->allow_extra_args(false);
  run->add_option("--log", run_logs,
                  "log this signal instead of the diagram's list (repeatable); SIGNAL:K logs it every K-th output time")
      ->allow_extra_args(false);
  run->add_option("--compression", run_compression,
                  "HDF5 compression: none (default), gzip (shuffle + deflate, level 1) or gzip:N (N = 1..9)");
  run->add_option("--every", run_every, "log every K-th output time (signals without their own K; events always)");
  run->add_flag("--quiet,-q", quiet, "print nothing on success (and no progress line unless --progress)");
  run->add_flag("--progress", progress, "show the progress line even when stderr is not a terminal");
  run->add_flag("--plot", plot, "also draw the diagram's plots (PNG, needs gnuplot; writes signals.csv too)");
  ov.add_to(*run);
  add_plugin_option(run);
  add_set_option(run);

  // check
  auto* check = app.add_subcommand("check", "validate diagrams, listing every problem found");
  std::vector<std::string> check_files;
  check->add_option("diagrams", check_files, "diagram JSON files")->required();
  add_plugin_option(check);
  add_set_option(check);

  // signals
  auto* sigs = app.add_subcommand("signals", "list every signal a diagram can log (block.port, size, logged or not)");
  std::string sigs_file;
  bool sigs_json = false;
  sigs->add_option("diagram", sigs_file, "diagram JSON file")->required();
  sigs->add_flag("--json", sigs_json, "as JSON");
  add_plugin_option(sigs);
  add_set_option(sigs);

  // draw
  auto* draw = app.add_subcommand("draw", "draw a diagram (Graphviz): blocks, ports, wires, subsystems, loops");
  std::string draw_file, draw_out;
  bool draw_flat = false;
  int draw_depth = -1;
  draw->add_option("diagram", draw_file, "diagram JSON file")->required();
  draw->add_option("--out,-o", draw_out, "FILE.svg, .png, .pdf (through Graphviz's dot) or .dot (default: <diagram>.svg here)");
  draw->add_flag("--flat", draw_flat, "the flattened diagram: no subsystem boxes, hierarchical names");
  draw->add_option("--depth", draw_depth, "draw subsystems nested N levels deep or more as single blocks (0: every one)")
      ->check(CLI::Range(0, 64));
  add_plugin_option(draw);
  add_set_option(draw);

  // plot
  auto* plot_cmd = app.add_subcommand("plot", "draw the plots of one or more finished runs (overlaid)");
  std::vector<std::string> plot_dirs, plot_labels;
  std::string plot_out, plot_diagram;
  plot_cmd->add_option("dirs", plot_dirs, "results folders (each with signals.csv)")->required();
  plot_cmd->add_option("--labels", plot_labels, "legend label per folder (default: folder names)");
  plot_cmd->add_option("--out,-o", plot_out, "where the PNGs go (default: the first folder)");
  plot_cmd->add_option("--diagram", plot_diagram,
                       "take the \"plots\" section from this diagram (default: <first folder>/diagram.json)");

  // compare
  auto* cmp = app.add_subcommand("compare", "run a diagram with several solvers and compare cost and accuracy");
  std::string cmp_file, cmp_out, cmp_ref = "bdf:rtol=1e-12,atol=1e-14";
  std::vector<std::string> cmp_solvers, cmp_signals;
  bool cmp_stiffness = false, cmp_no_plots = false;
  double cmp_inaccurate = 0.1;
  Overrides cmp_ov;
  cmp->add_option("diagram", cmp_file, "diagram JSON file")->required();
  std::string solver_keys;
  for (const char* k : kSolverSettingKeys) solver_keys += std::string(solver_keys.empty() ? "" : ", ") + k;
  cmp->add_option("--solvers", cmp_solvers,
                  "configurations method[:key=value,...], e.g. bdf:rtol=1e-6 rk4:dt=1e-4 bdf:max_order=4 "
                  "(keys: the simulation settings " + solver_keys + ")")
      ->required();
  auto* cmp_ref_opt = cmp->add_option("--reference", cmp_ref,
                                      "the reference configuration (a diagram with sample hits: rk4 at dt = the "
                                      "smallest Ts / 10 unless given)")
                         ->capture_default_str();
  cmp->add_option("--out,-o", cmp_out, "results folder (default results/compare-<diagram name>)");
  cmp->add_option("--signals", cmp_signals, "compare only these logged signals (prefixes: plant.y tracking_error.y)");
  cmp->add_flag("--stiffness", cmp_stiffness, "add the stiffness report (eigenvalues along the reference run)");
  cmp->add_flag("--no-plots", cmp_no_plots, "skip the PNG plots");
  cmp->add_option("--inaccurate-above", cmp_inaccurate,
                  "mark a run inaccurate when its largest error relative to the signal's size is above this")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmp_ov.add_to(*cmp);
  add_plugin_option(cmp);
  add_set_option(cmp);

  // stiffness
  auto* stf = app.add_subcommand("stiffness", "eigenvalues of the closed loop's Jacobian along a reference run");
  std::string stf_file, stf_ref = "bdf:rtol=1e-10,atol=1e-12";
  std::vector<double> stf_times;
  bool stf_json = false;
  Overrides stf_ov;
  stf->add_option("diagram", stf_file, "diagram JSON file")->required();
  stf->add_option("--times", stf_times, "analysis times (default: 2, 25, 50, 75 and 100 % of the run)");
  stf->add_option("--reference", stf_ref, "solver configuration of the reference run")->capture_default_str();
  stf->add_flag("--json", stf_json, "machine-readable output");
  stf_ov.add_to(*stf);
  add_plugin_option(stf);
  add_set_option(stf);

  // check-jacobian
  auto* cj = app.add_subcommand("check-jacobian", "compare the Jacobian blocksim assembles from the blocks' partial "
                                                  "derivatives with central differences, at points along a run");
  std::string cj_file;
  int cj_points = 5, cj_top = 10;
  double cj_tol = 1e-5;
  bool cj_json = false;
  Overrides cj_ov;
  cj->add_option("diagram", cj_file, "diagram JSON file")->required();
  cj->add_option("--points", cj_points, "instants along the run, t_start and t_final included")->capture_default_str()->check(CLI::Range(1, 1000));
  cj->add_option("--top", cj_top, "worst entries to list")->capture_default_str()->check(CLI::Range(1, 10000));
  cj->add_option("--tolerance", cj_tol, "largest error accepted (relative to the largest entry of its row); above it the exit status is 1")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cj->add_flag("--json", cj_json, "machine-readable output");
  cj_ov.add_to(*cj);
  add_plugin_option(cj);
  add_set_option(cj);

  // stability
  auto* stab = app.add_subcommand("stability", "the paper's Lyapunov checks on the diagram's gains: (39) for estimator "
                                               "(45), the composite system (63)-(69) of law and observer");
  std::string stab_file;
  double stab_q = 1.0;
  bool stab_json = false;
  stab->add_option("diagram", stab_file, "diagram JSON file")->required();
  stab->add_option("--q", stab_q, "Q = q I in (64) (default 1)")->check(CLI::PositiveNumber);
  stab->add_flag("--json", stab_json, "machine-readable output");
  std::vector<double> stab_times;
  bool stab_no_run = false;
  stab->add_option("--times", stab_times, "times at which gamma = |delta| / |e_obs| is measured on the run (default: ten, "
                                          "evenly spaced up to t_final)")
      ->allow_extra_args(true);
  stab->add_flag("--no-run", stab_no_run, "only the matrix checks: do not run the diagram to measure gamma");
  add_plugin_option(stab);
  add_set_option(stab);

  // linearize
  auto* lin = app.add_subcommand("linearize", "linear model A, B, C, D of the closed loop about a point of its run, "
                                              "with its poles and the blocks they belong to");
  std::string lin_file, lin_out;
  std::optional<double> lin_at;
  std::vector<std::string> lin_inputs, lin_outputs;
  bool lin_json = false;
  Overrides lin_ov;
  lin->add_option("diagram", lin_file, "diagram JSON file")->required();
  lin->add_option("--at", lin_at, "the time to linearize at: the diagram runs to it first (default: t_start, the initial state)");
  lin->add_option("--inputs", lin_inputs,
                  "signals cut open as inputs (block.port or block.port[i]); their perturbation reaches everything downstream")
      ->allow_extra_args(true);
  lin->add_option("--outputs", lin_outputs, "signals taken as outputs (block.port or block.port[i])")->allow_extra_args(true);
  lin->add_option("--out,-o", lin_out, "write linearization.json (t, state/input/output names, A, B, C, D, modes) here");
  lin->add_flag("--json", lin_json, "print the JSON instead of the text report");
  bool lin_trim = false, lin_bode = false;
  std::vector<double> lin_state, lin_omega;
  lin->add_flag("--trim", lin_trim,
                "linearize about an equilibrium: Newton on dx/dt = 0 from the point (--at, --state), time, modes and "
                "sources held");
  lin->add_option("--state", lin_state, "linearize about this state (all states, in the order of the report)")
      ->allow_extra_args(true);
  lin->add_flag("--bode", lin_bode,
                "frequency response of every input -> output pair, with gain and phase margins (writes bode.csv with --out)");
  bool lin_plot = false;
  std::vector<std::string> lin_formats;
  lin->add_option("--format,-f", lin_formats,
                  "with --out: linearization.json always, and linearization.mat (mat) and/or linearization.h5 (hdf5); "
                  "several with commas")
      ->delimiter(',')
      ->check(CLI::IsMember({"json", "mat", "hdf5"}));
  lin->add_flag("--plot", lin_plot, "with --bode and --out: also draw bode.png (needs gnuplot)");
  lin->add_option("--omega", lin_omega, "FROM TO [POINTS]: the Bode frequencies [rad/s], log-spaced (default 1e-2 1e4 400)")
      ->expected(2, 3);
  lin_ov.add_to(*lin);
  add_plugin_option(lin);
  add_set_option(lin);

  // sweep, sweep-merge
  SweepCommand sweep_cmd;
  sweep_cmd.add_to(app);
  add_plugin_option(sweep_cmd.sweep);
  add_set_option(sweep_cmd.sweep);

  // blocks
  auto* blocks = app.add_subcommand("blocks", "list block types with their ports and parameters");
  bool blocks_json = false;
  std::string blocks_type;
  blocks->add_flag("--json", blocks_json, "machine-readable output");
  blocks->add_option("type", blocks_type, "show only this block type");
  add_plugin_option(blocks);

  // schema
  auto* schema = app.add_subcommand("schema", "print the JSON Schema (draft 2020-12) of diagram files, "
                                              "with every block type (and those of --plugin)");
  add_plugin_option(schema);

  if (argc > 1 && argv[1][0] != '-') {
    bool known = false;
    for (const auto* sub : app.get_subcommands({})) known = known || sub->get_name() == argv[1];
    if (!known) {
      err << "blocksim: unknown command \"" << argv[1]
          << "\" (commands: run, check, signals, draw, blocks, schema, plot, compare, stiffness, check-jacobian, linearize, stability, sweep, sweep-merge; see blocksim --help)\n";
      return kExitBadInput;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    std::ostringstream o, eo;
    const int code = app.exit(e, o, eo);
    out << o.str();
    // The option parser's message says what is wrong; say which command said it.
    std::string prefix = "blocksim";
    for (const auto* sc : app.get_subcommands()) prefix += " " + sc->get_name();
    err << (code != 0 && !eo.str().empty() ? prefix + ": " : "") << eo.str();
    return code == 0 ? kExitOk : kExitBadInput;
  }

  if (const std::string bad = non_finite_option(app); !bad.empty()) {
    err << "blocksim: " << bad << "\n";
    return kExitBadInput;
  }

  BlockRegistry registry;
  register_standard_blocks(registry);

  LoadOptions load_options;
  for (const auto& p : include_paths) load_options.include_paths.emplace_back(p);

  try {
    for (const auto& a : sets) load_options.set.push_back(parse_override(a));
    for (const auto& p : plugins) load_plugin(p, registry);
    if (*blocks) {
      if (blocks_type.size() > 5 && blocks_type.ends_with(".json")) {  // a subsystem file
        LoadOptions lo = load_options;
        lo.as_subsystem = true;
        DiagramForDrawing d = load_for_drawing(blocks_type, registry, lo);
        if (!d.problems.empty()) throw InputError(blocks_type, d.problems);
        if (!d.spec.has_interface)
          throw InputError(blocks_type + ": has no \"interface\", so it is a diagram, not a subsystem (blocksim check describes it)");
        print_type_entries(json::array({describe_subsystem(d, registry)}), blocks_json, out);
        return kExitOk;
      }
      if (!blocks_type.empty() && !registry.find(blocks_type)) {
        err << "blocksim blocks: unknown block type \"" << blocks_type << "\"\n";
        return kExitBadInput;
      }
      print_block_types(registry, blocks_type, blocks_json, out);
      return kExitOk;
    }
    if (*sweep_cmd.sweep || *sweep_cmd.merge) return sweep_cmd.execute(registry, load_options, stop, out, err);
    if (*schema) {
      out << diagram_schema(registry).dump(2) << "\n";
      return kExitOk;
    }

    if (*check) {
      int rc = kExitOk;
      for (const auto& f : check_files) {
        try {
          LoadOptions lo = load_options;
          lo.as_subsystem = true;  // a file with an "interface" is checked as a subsystem
          LoadedDiagram d = load_diagram(f, registry, lo);
          if (d.spec.as_subsystem) {
            const json desc = describe_subsystem(drawing_of(d.spec, registry), registry);
            auto ports = [](const json& list) {
              std::string s;
              for (const auto& p : list) s += (s.empty() ? "" : ", ") + p["name"].get<std::string>() + "[" + std::to_string(p["size"].get<int>()) + "]";
              return s.empty() ? std::string("none") : s;
            };
            out << f << ": ok as a subsystem (" << d.spec.blocks.size() << " blocks, " << desc["states_with_defaults"].get<int>()
                << " states; inputs " << ports(desc["inputs"]) << "; outputs " << ports(desc["outputs"]) << "; "
                << desc["params"].size() << " exposed parameters; `blocksim blocks " << f << "` describes them)\n";
            continue;
          }
          Diagnostics pd;
          check_plot_signals(d.spec.plots, d.diagram->logged_columns(), JsonPath() / "plots", pd);
          if (!pd.empty()) throw InputError(f, pd);
          out << f << ": ok (" << d.diagram->num_blocks() << " blocks, " << d.diagram->size()
              << " states, " << d.diagram->logged_width() << " logged signals)\n";
          // Sample times, as text (Simulink shows them as colours): a line per block once
          // any block is discrete.
          std::vector<std::string> rates;
          bool any_discrete = false;
          const std::vector<BlockRate> rate = block_rates(d.diagram->wiring());
          for (int b = 0; b < d.diagram->num_blocks(); ++b) {
            any_discrete = any_discrete || rate[static_cast<std::size_t>(b)].kind == BlockRate::discrete;
            rates.push_back("  " + d.diagram->block_name(b) + ": " + rate[static_cast<std::size_t>(b)].describe());
          }
          if (any_discrete) {
            out << "sample times [Ts, offset] (s):\n";
            for (const auto& line : rates) out << line << "\n";
          }
        } catch (const InputError& e) {
          err << e.what();
          err << f << ": " << e.diagnostics().size() << " problem(s)\n";
          rc = kExitBadInput;
        }
      }
      return rc;
    }

    if (*run) {
      // --log and --every replace the diagram's log list and output.every.
      if (!run_logs.empty()) {
        std::vector<LogSpec> logs;
        for (std::size_t i = 0; i < run_logs.size(); ++i) {
          const std::string& e = run_logs[i];
          LogSpec l{e, Origin(JsonPath::raw("--log")), 0};
          if (const auto colon = e.rfind(':'); colon != std::string::npos) {
            l.signal = e.substr(0, colon);
            Diagnostics ed;
            json k = json::parse(e.substr(colon + 1), nullptr, /*allow_exceptions=*/false);
            if (!read_every(k, JsonPath::raw("--log"), l.every, ed))
              throw InputError("--log " + e + ": after the colon comes how often to log (a whole number >= 1)");
          }
          logs.push_back(l);
        }
        load_options.log = logs;
      }
      if (run_every) {
        Diagnostics ed;
        int k = 0;
        if (!read_every(json::parse(*run_every, nullptr, false), JsonPath::raw("--every"), k, ed))
          throw InputError("--every: expected a whole number from 1 to 1e9, got \"" + *run_every + "\"");
        load_options.log_every = k;
      }
      LoadedDiagram d = load_diagram(run_file, registry, load_options);
      SimulationSettings settings = d.spec.simulation;
      Diagnostics diags;
      ov.apply(settings, diags);
      // With --log the diagram's plots may name signals not logged now: that matters only
      // when they are drawn.
      if (run_logs.empty() || plot) check_plot_signals(d.spec.plots, d.diagram->logged_columns(), JsonPath() / "plots", diags);
      if (!diags.empty()) throw InputError(run_file, diags);
      if (out_dir.empty()) out_dir = (fs::path("results") / fs::path(run_file).stem()).string();
      {  // A results folder that cannot be one is bad input: found now, not after the run.
        std::error_code ec;
        if (fs::exists(out_dir, ec) && !fs::is_directory(out_dir, ec))
          throw InputError("--out: " + out_dir + " exists and is not a folder");
      }
      RunDescription desc;
      desc.diagram_name = d.spec.name;
      desc.diagram_file = run_file;
      desc.diagram_text = d.spec.text;
      desc.settings = settings;
      desc.flat_diagram_text = flattened_diagram_json(d.spec, settings).dump(2) + "\n";
      desc.sources = d.spec.sources;
      for (const auto& p : plugins) {  // --plugin libraries (loaded before the diagram)
        std::error_code ec;
        const std::string c = fs::canonical(p, ec).string();
        desc.sources.push_back(SourceFile{"plugin", c, sha256_file_hex(c), fs::file_size(c, ec)});
      }
      for (const auto& f : run_formats.empty() ? d.spec.formats : run_formats) {
        if (results_file_name(f).empty())
          throw InputError("--format: unknown format \"" + f + "\" (known: csv, hdf5, mat)");
        if (std::find(desc.formats.begin(), desc.formats.end(), f) == desc.formats.end()) desc.formats.push_back(f);
      }
      desc.hdf5_gzip_level = parse_compression(run_compression.value_or(d.spec.compression));
      if (desc.hdf5_gzip_level < 0)
        throw InputError("--compression: expected none, gzip or gzip:N (N = 1..9), got \"" + *run_compression + "\"");
      if (desc.formats.empty() || (plot && std::find(desc.formats.begin(), desc.formats.end(), "csv") == desc.formats.end()))
        desc.formats.insert(desc.formats.begin(), "csv");

      ResultsFolder folder(out_dir, desc);
      // The progress line: on a terminal after a second; from the start with --progress.
      ProgressSink progress_line(err, progress ? 0.0 : 1.0);
      const bool show_progress = progress || (!quiet && ::isatty(STDERR_FILENO));
      SimulationResult r = simulate(*d.diagram, settings, folder.sink(show_progress ? &progress_line : nullptr), stop);
      folder.finish(r);
      std::string files;
      for (const auto& f : desc.formats) files += (files.empty() ? "" : ", ") + results_file_name(f);
      if (!r.complete) {
        err << "blocksim run: " << run_file << ": simulation failed: " << r.failure << "\n";
        err << "blocksim run: kept " << r.rows() << " rows up to t = " << r.t_reached << " in " << out_dir << " ("
            << files << "; stats.json says \"complete\": false)\n";
        return kExitSimulationFailed;
      }
      if (!quiet) out << d.spec.name << ": " << summary_line(r) << "; wrote " << out_dir << " (" << files << ")\n";
      if (plot) {
        try {
          // A diagram without "plots" gets one panel per logged port (signals.png).
          const json plots = d.spec.plots.empty() ? default_plots(d.diagram->logged_columns()) : d.spec.plots;
          auto figures = make_plots(plots, {{out_dir, ""}}, out_dir);
          for (const auto& f : figures) folder.add_file(fs::path(f).filename().string());
          folder.add_file("plots.gp");
          if (!quiet)
            out << "plots: " << figures.size() << " figure(s) in " << out_dir
                << (d.spec.plots.empty() ? " (the diagram has no \"plots\": every logged signal, by port)" : "") << "\n";
          // The diagram's drawing beside its plots (the loop that made them).
          folder.add_file("diagram.svg");
          write_drawing(diagram_dot(drawing_of(d.spec, registry)), fs::path(out_dir) / "diagram.svg");
          if (!quiet) out << "drawing: " << (fs::path(out_dir) / "diagram.svg").string() << "\n";
        } catch (const std::exception& e) {
          err << "blocksim run: plotting failed: " << e.what() << "\n";
          return kExitSimulationFailed;
        }
      }
      return kExitOk;
    }

    if (*stab) {
      LoadedDiagram d = load_diagram(stab_file, registry, load_options);
      const SimulationSettings& settings = d.spec.simulation;
      std::vector<double> times = stab_times;
      if (times.empty() && !stab_no_run)
        for (int k = 1; k <= 10; ++k) times.push_back(settings.t_start + (settings.t_final - settings.t_start) * k / 10.0);
      for (double t : times)
        if (!(t > settings.t_start && t <= settings.t_final))
          throw InputError("--times: " + fmt_number(t) + " is outside (t_start, t_final] = (" + fmt_number(settings.t_start) +
                           ", " + fmt_number(settings.t_final) + "]");
      const StabilityReport rep =
          stab_no_run ? stability_report(*d.diagram, stab_q) : stability_report(*d.diagram, stab_q, settings, times);
      out << (stab_json ? rep.to_json().dump(2) + "\n" : rep.to_text());
      return kExitOk;
    }

    if (*lin) {
      LoadedDiagram d = load_diagram(lin_file, registry, load_options);
      SimulationSettings settings = d.spec.simulation;
      Diagnostics diags;
      lin_ov.apply(settings, diags);
      if (!diags.empty()) throw InputError(lin_file, diags);
      const double at = lin_at.value_or(settings.t_start);
      if (!(at >= settings.t_start && at <= settings.t_final))
        throw InputError("--at: " + fmt_number(at) + " is outside [t_start, t_final] = [" + fmt_number(settings.t_start) +
                         ", " + fmt_number(settings.t_final) + "]");
      const auto inputs = resolve_scalar_signals(*d.diagram, lin_inputs, "--inputs");
      const auto outputs = resolve_scalar_signals(*d.diagram, lin_outputs, "--outputs");
      LinearModel model;
      try {
        OperatingPoint point;
        point.trim = lin_trim;
        if (!lin_state.empty()) point.state = Eigen::Map<const Eigen::VectorXd>(lin_state.data(), static_cast<Eigen::Index>(lin_state.size()));
        model = linearize_at(*d.diagram, settings, at, inputs, outputs, point);
      } catch (const SimulationError& e) {
        err << "blocksim linearize: " << lin_file << ": " << e.what() << "\n";
        return kExitSimulationFailed;
      }
      json j = model.to_json();
      std::string bode_text;
      bool plot_failed = false;
      if (lin_bode) {
        if (inputs.empty() || outputs.empty()) throw InputError("--bode needs --inputs and --outputs");
        const std::vector<double> omega = log_frequencies(lin_omega.empty() ? 1e-2 : lin_omega[0],
                                                          lin_omega.size() < 2 ? 1e4 : lin_omega[1],
                                                          lin_omega.size() < 3 ? 400 : static_cast<int>(lin_omega[2]));
        std::vector<FrequencyResponse> frs;
        for (int o = 0; o < static_cast<int>(outputs.size()); ++o)
          for (int i = 0; i < static_cast<int>(inputs.size()); ++i) frs.push_back(frequency_response(model, i, o, omega));
        std::ostringstream text, csv;
        auto csv_field = [](const std::string& f) {  // RFC 4180 quoting
          if (f.find_first_of(",\"\n\r") == std::string::npos) return f;
          std::string q = "\"";
          for (char c : f) q += c == '"' ? std::string("\"\"") : std::string(1, c);
          return q + "\"";
        };
        csv << "omega";
        text << "frequency response (" << fmt_number(omega.front()) << " to " << fmt_number(omega.back()) << " rad/s):\n";
        json margins = json::array();
        for (const auto& fr : frs) {
          const std::string pair = fr.input + " -> " + fr.output;
          csv << "," << csv_field("mag_db " + pair) << "," << csv_field("phase_deg " + pair);
          auto opt = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
          margins.push_back({{"input", fr.input}, {"output", fr.output}, {"gain_crossover", opt(fr.gain_crossover)},
                             {"phase_margin_deg", opt(fr.phase_margin_deg)}, {"phase_crossover", opt(fr.phase_crossover)},
                             {"gain_margin_db", opt(fr.gain_margin_db)}});
          text << "  " << pair << ": ";
          if (fr.phase_margin_deg) text << "phase margin " << fmt_number(*fr.phase_margin_deg) << " deg at " << fmt_number(*fr.gain_crossover) << " rad/s";
          else text << "no gain crossover";
          text << "; ";
          if (fr.gain_margin_db) text << "gain margin " << fmt_number(*fr.gain_margin_db) << " dB at " << fmt_number(*fr.phase_crossover) << " rad/s";
          else text << "no phase crossover";
          text << "\n";
        }
        csv << "\n";
        for (std::size_t k = 0; k < omega.size(); ++k) {
          csv << fmt_number(omega[k]);
          for (const auto& fr : frs) csv << "," << fmt_number(fr.magnitude_db[k]) << "," << fmt_number(fr.phase_deg[k]);
          csv << "\n";
        }
        j["margins"] = margins;
        bode_text = text.str();
        if (!lin_out.empty()) {
          fs::create_directories(lin_out);
          write_file_atomically(fs::path(lin_out) / "bode.csv", csv.str());
          if (lin_plot) {
            std::vector<std::string> pairs;
            for (const auto& fr : frs) pairs.push_back(fr.input + " -> " + fr.output);
            try {
              bode_text += "plot: " + make_bode_plot(fs::path(lin_out) / "bode.csv", pairs, lin_out).string() + "\n";
            } catch (const std::exception& e) {
              err << "blocksim linearize: plotting failed: " << e.what() << "\n";
              plot_failed = true;
            }
          }
        }
      } else if (lin_plot) {
        throw InputError("--plot draws the Bode plot: it needs --bode and --out");
      }
      if (lin_plot && lin_out.empty()) throw InputError("--plot draws the Bode plot: it needs --bode and --out");
      if (!lin_formats.empty() && lin_out.empty()) throw InputError("--format writes files: it needs --out");
      std::vector<fs::path> written;
      if (!lin_out.empty()) {
        fs::create_directories(lin_out);
        write_file_atomically(fs::path(lin_out) / "linearization.json", j.dump(2) + "\n");
        written.push_back(fs::path(lin_out) / "linearization.json");
        for (const auto& f : lin_formats) {
          if (f == "mat") write_linear_model_mat(model, written.emplace_back(fs::path(lin_out) / "linearization.mat"));
          if (f == "hdf5") write_linear_model_hdf5(model, written.emplace_back(fs::path(lin_out) / "linearization.h5"));
        }
      }
      out << (lin_json ? j.dump(2) + "\n" : model.to_text() + bode_text);
      if (!lin_json)
        for (const auto& w : written) out << "wrote " << w.string() << "\n";
      if (plot_failed) return kExitSimulationFailed;
      return kExitOk;
    }

    if (*cj) {
      LoadedDiagram d = load_diagram(cj_file, registry, load_options);
      SimulationSettings settings = d.spec.simulation;
      Diagnostics diags;
      cj_ov.apply(settings, diags);
      if (!diags.empty()) throw InputError(cj_file, diags);
      const CompiledDiagram& cd = *d.diagram;
      std::vector<JacobianComparison> points;
      std::vector<int> differenced;
      try {
        RunContext probe(cd);
        if (cd.size() > 0) differenced = probe.jacobian_assembler().differenced_blocks();
        points = check_jacobian_along_run(cd, settings, cj_points, cj_top);
      } catch (const SimulationError& e) {
        err << "blocksim check-jacobian: " << cj_file << ": " << e.what() << "\n";
        return kExitSimulationFailed;
      }
      double worst = 0;
      long outside = 0;
      for (const auto& p : points) worst = std::max(worst, p.max_error), outside += p.outside_pattern;
      const bool ok = worst <= cj_tol && outside == 0;
      std::vector<std::string> diff_names;
      for (int b : differenced) diff_names.push_back(cd.block_name(b) + " (" + cd.block_type(b) + ")");
      if (cj_json) {
        json j = {{"diagram", cd.name()}, {"states", cd.size()}, {"tolerance", cj_tol}, {"max_error", worst}, {"ok", ok},
                  {"differenced_blocks", diff_names}, {"points", json::array()}};
        for (const auto& p : points) j["points"].push_back(to_json(p, cd));
        out << j.dump(2) << "\n";
      } else {
        const long nnz = points.empty() ? 0 : points.front().nnz;
        out << "check-jacobian " << cd.name() << ": " << cd.size() << " states, " << nnz << " entries in the pattern ("
            << short_number(cd.size() ? 100.0 * static_cast<double>(nnz) / (static_cast<double>(cd.size()) * cd.size()) : 0.0)
            << " % of a dense matrix)\n";
        out << "blocks differenced on their own states and inputs (no partial derivatives of their own): "
            << (diff_names.empty() ? std::string("none") : "") ;
        for (std::size_t i = 0; i < diff_names.size(); ++i) out << (i ? ", " : "") << diff_names[i];
        out << "\n\n";
        for (const auto& p : points) {
          out << "t = " << fmt_number(p.t) << ": max error " << short_number(p.max_error) << " over " << p.columns_checked
              << " columns";
          if (p.outside_pattern) out << ", " << p.outside_pattern << " nonzero entries OUTSIDE the assembled pattern";
          out << "\n";
          for (const auto& e : p.worst) {
            if (e.error < 1e-14) break;
            out << "    " << short_number(e.error) << "  d(" << cd.describe_state(e.row) << ")' / d(" << cd.describe_state(e.col)
                << "): assembled " << fmt_number(e.assembled) << ", differenced " << fmt_number(e.differenced) << "\n";
          }
        }
        out << (ok ? "ok" : "FAILED") << ": largest error " << short_number(worst) << (ok ? " <= " : " > ") << "tolerance "
            << fmt_number(cj_tol) << (outside ? " (and entries outside the pattern)" : "") << "\n";
      }
      return ok ? kExitOk : kExitSimulationFailed;
    }

    if (*cmp || *stf) {
      const std::string& file = *cmp ? cmp_file : stf_file;
      LoadedDiagram d = load_diagram(file, registry, load_options);
      SimulationSettings settings = d.spec.simulation;
      Diagnostics diags;
      (*cmp ? cmp_ov : stf_ov).apply(settings, diags);
      if (!diags.empty()) throw InputError(file, diags);
      if (*stf) {
        const SolverConfig ref = parse_solver_config(stf_ref, settings, "--reference");
        SimulationSettings rs = settings;
        rs.solver = ref.settings;
        const auto times = stf_times.empty() ? default_stiffness_times(settings) : stf_times;
        for (double t : times)
          if (!(t > settings.t_start && t <= settings.t_final))
            throw InputError("--times: " + fmt_number(t) + " is outside (t_start, t_final]");
        const StiffnessReport rep = stiffness_report(*d.diagram, rs, times);
        out << (stf_json ? rep.to_json().dump(2) + "\n" : rep.to_text());
        return rep.failure.empty() ? kExitOk : kExitSimulationFailed;
      }
      std::vector<SolverConfig> configs;
      for (const auto& s : cmp_solvers) configs.push_back(parse_solver_config(s, settings));
      // With sample hits, BDF at 1e-12 restarts at every hit and runs out of steps: a
      // one-step reference at a tenth of the fastest sample time is exact at the hits.
      if (cmp_ref_opt->count() == 0) {
        double ts = 0;
        for (int b = 0; b < d.diagram->num_blocks(); ++b)
          if (const auto* disc = dynamic_cast<const DiscreteBlock*>(&d.diagram->block(b)))
            ts = ts == 0 ? disc->sample_time().period : std::min(ts, disc->sample_time().period);
        if (ts > 0) {
          SimulationSettings probe = settings;
          probe.solver.method = "rk4";
          probe.solver.dt = ts / 10;
          if (fixed_step_sample_time_problem(probe, *d.diagram).empty()) {
            cmp_ref = "rk4:dt=" + fmt_number(ts / 10);
            out << "reference " << cmp_ref << ": the diagram has sample hits (every " << fmt_number(ts)
                << " s), where BDF restarts; --reference chooses another\n";
          }
        }
      }
      const SolverConfig ref = parse_solver_config(cmp_ref, settings, "--reference");
      if (cmp_out.empty()) cmp_out = (fs::path("results") / ("compare-" + fs::path(file).stem().string())).string();
      Comparison c = compare_solvers(*d.diagram, settings, ref, configs, cmp_signals, stop,
                                     d.spec.reference.given() && d.spec.reference.t == settings.t_final ? &d.spec.reference : nullptr);
      c.inaccurate_above = cmp_inaccurate;
      fs::create_directories(cmp_out);
      nlohmann::json j = c.to_json();
      std::string md = c.to_markdown();
      if (cmp_stiffness) {
        SimulationSettings rs = settings;
        rs.solver = ref.settings;
        const StiffnessReport rep = stiffness_report(*d.diagram, rs, default_stiffness_times(settings));
        j["stiffness"] = rep.to_json();
        md += "\n## Stiffness\n\n```\n" + rep.to_text() + "```\n";
      }
      write_file_atomically(fs::path(cmp_out) / "compare.json", j.dump(2) + "\n");
      write_file_atomically(fs::path(cmp_out) / "compare.md", md);
      write_file_atomically(fs::path(cmp_out) / "compare.csv", c.to_csv());
      out << c.to_text();
      if (cmp_stiffness) out << "stiffness: " << (j["stiffness"]["stiff"].get<bool>() ? "stiff" : "not stiff") << " (see compare.md)\n";
      if (!cmp_no_plots) {
        try {
          make_comparison_plots(c, cmp_out);
        } catch (const std::exception& e) {
          err << "blocksim compare: plotting failed: " << e.what() << "\n";
          return kExitSimulationFailed;
        }
      }
      out << "wrote " << cmp_out << "/compare.{md,csv,json}" << (cmp_no_plots ? "" : ", work_precision.png, error_over_time.png")
          << "\n";
      if (!c.reference.complete) {
        err << "blocksim compare: the reference run failed: " << c.reference.failure << "\n";
        return kExitSimulationFailed;
      }
      return kExitOk;
    }

    if (*sigs) {
      LoadedDiagram d = load_diagram(sigs_file, registry, load_options);
      const CompiledDiagram& cd = *d.diagram;
      std::set<std::string> logged;
      for (const auto& c : cd.logged_columns()) logged.insert(c.substr(0, c.rfind('[')));
      json list = json::array();
      std::size_t width = 6;
      for (int b = 0; b < cd.num_blocks(); ++b)
        for (int i = 0; i < cd.block(b).num_outputs(); ++i) {
          const auto& op = cd.block(b).output_port(i);
          const std::string name = cd.block_name(b) + "." + op.name;
          width = std::max(width, name.size());
          list.push_back({{"signal", name}, {"size", op.size}, {"logged", logged.count(name) > 0},
                          {"block_type", cd.block_type(b)}, {"size_rule", op.doc}});
        }
      if (sigs_json) {
        out << list.dump(2) << "\n";
        return kExitOk;
      }
      out << d.spec.name << ": " << list.size() << " signals, " << logged.size() << " logged ("
          << cd.logged_width() << " columns); log a signal with \"log\" in the diagram or --log SIGNAL\n";
      out << std::left << std::setw(static_cast<int>(width) + 2) << "signal" << std::setw(6) << "size" << std::setw(8)
          << "logged" << "block type\n";
      for (const auto& e : list)
        out << std::left << std::setw(static_cast<int>(width) + 2) << e["signal"].get<std::string>() << std::setw(6)
            << e["size"].get<int>() << std::setw(8) << (e["logged"].get<bool>() ? "yes" : "no")
            << e["block_type"].get<std::string>() << "\n";
      return kExitOk;
    }

    if (*draw) {
      DiagramForDrawing d = load_for_drawing(draw_file, registry, load_options);
      const std::string dest = draw_out.empty() ? fs::path(draw_file).stem().string() + ".svg" : draw_out;
      try {
        write_drawing(diagram_dot(d, {draw_flat, draw_depth}), dest);
      } catch (const std::runtime_error& e) {
        err << "blocksim draw: " << e.what() << "\n";
        return kExitSimulationFailed;
      }
      if (!d.problems.empty()) {  // drawn anyway: the picture shows what is wrong (a loop in red)
        err << d.problems.to_string(draw_file);
        err << "blocksim draw: wrote " << dest << "; the diagram has " << d.problems.size() << " problem(s)\n";
        return kExitBadInput;
      }
      out << "wrote " << dest << " (" << d.wiring.blocks.size() << " blocks)\n";
      return kExitOk;
    }

    if (*plot_cmd) {
      if (!plot_labels.empty() && plot_labels.size() != plot_dirs.size())
        throw InputError("--labels: give one label per folder (" + std::to_string(plot_dirs.size()) +
                         " folders, " + std::to_string(plot_labels.size()) + " labels)");
      std::vector<PlotRun> runs;
      for (std::size_t i = 0; i < plot_dirs.size(); ++i) {
        if (!fs::exists(fs::path(plot_dirs[i]) / "signals.csv"))
          throw InputError(plot_dirs[i] + ": no signals.csv here (run `blocksim run` first)");
        // A FIFO or a device there would block the header's read and gnuplot for ever.
        if (!fs::is_regular_file(fs::path(plot_dirs[i]) / "signals.csv"))
          throw InputError(plot_dirs[i] + "/signals.csv is not a regular file (a pipe, device or socket)");
        std::string label = plot_labels.empty() ? (plot_dirs.size() > 1 ? fs::path(plot_dirs[i]).filename().string() : "")
                                                : plot_labels[i];
        if (const std::string bad = describe_control_character(label); !bad.empty())
          throw InputError("--labels: label " + std::to_string(i + 1) + " contains " + bad +
                           " (control characters are not allowed in plot text)");
        runs.push_back({plot_dirs[i], label});
      }
      const std::string dfile = plot_diagram.empty() ? (fs::path(plot_dirs[0]) / "diagram.json").string() : plot_diagram;
      Diagnostics pd;
      DiagramSpec spec = read_diagram_file(dfile, pd);
      if (!pd.empty()) throw InputError(dfile, pd);
      // (read_diagram_file checked the plots section; make_plots checks the columns.) Without
      // one: a panel per port logged in the first run.
      const json plots = spec.plots.empty() ? default_plots(csv_columns(fs::path(plot_dirs[0]) / "signals.csv")) : spec.plots;
      const std::string dest = plot_out.empty() ? plot_dirs[0] : plot_out;
      auto figures = make_plots(plots, runs, dest);
      out << "plots: " << figures.size() << " figure(s) in " << dest << "\n";
      return kExitOk;
    }
  } catch (const InputError& e) {
    err << e.what();
    return kExitBadInput;
  } catch (const std::bad_alloc&) {
    err << "blocksim: out of memory (is a limit set with ulimit -v, or is the diagram very large?)\n";
    return kExitSimulationFailed;
  } catch (const std::exception& e) {
    err << "blocksim: error: " << e.what() << "\n";
    return kExitSimulationFailed;
  }
  return kExitOk;
}
}  // namespace

}  // namespace blocksim
