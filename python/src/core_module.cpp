// blocksim._core: the C++ engine for the Python package (python/blocksim/__init__.py wraps
// it). Diagrams load through the CLI's loader (the same checks and messages), runs go
// through simulate() with the CLI's results folder when `out` is given, and results come
// back as numpy arrays that view the C++ rows (no copy).
//
// Threads and signals: a run releases the GIL and integrates on a thread of its own while
// the calling thread checks for Python signals every 50 ms (PyErr_CheckSignals, under the
// GIL); Ctrl-C requests the run's stop, the run ends at the next step with its rows kept,
// and the Python layer raises KeyboardInterrupt carrying the partial result.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <condition_variable>
#include <exception>
#include <iostream>
#include <filesystem>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "app/commands/block_types.hpp"
#include "app/commands/settings_overrides.hpp"
#include "app/run_description_of.hpp"
#include "blocks/standard_blocks.hpp"
#include "framework/analysis/comparison.hpp"
#include "framework/analysis/linearize.hpp"
#include "framework/analysis/stiffness.hpp"
#include "framework/core/diagnostics.hpp"
#include "framework/core/params.hpp"
#include "framework/core/plugin.hpp"
#include "framework/core/registry.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/output/progress_sink.hpp"
#include "framework/output/results_folder.hpp"
#include "framework/solve/result_sink.hpp"
#include "framework/solve/run_context.hpp"
#include "framework/solve/saved_state.hpp"
#include "framework/solve/simulator.hpp"
#include "framework/sweep/sweep_runner.hpp"
#include "framework/sweep/sweep_spec.hpp"
#include "python_block.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace blocksim::python {
namespace {

// The block types diagrams loaded from Python can use: the built-in ones and those
// registered from Python (register_type), for the process's lifetime.
BlockRegistry& registry() {
  static BlockRegistry reg = [] {
    BlockRegistry r;
    register_standard_blocks(r);
    return r;
  }();
  return reg;
}

// A parameter of a Python block type, its type taken from its default.
ParamSpec param_of(const std::string& name, const py::handle& def) {
  if (py::isinstance<py::bool_>(def)) return ParamSpec::boolean(name, def.cast<bool>(), "");
  if (py::isinstance<py::int_>(def) || py::isinstance<py::float_>(def))
    return ParamSpec::number(name, def.cast<double>(), "");
  if (py::isinstance<py::str>(def)) return ParamSpec::string(name, def.cast<std::string>(), {}, "");
  const std::string text = py::str(py::module_::import("json").attr("dumps")(def));
  const nlohmann::json j = nlohmann::json::parse(text);
  if (j.is_array() && !j.empty() && j[0].is_array()) return ParamSpec::matrix(name, j, "");
  if (j.is_array()) return ParamSpec::vector(name, j, "");
  return ParamSpec::any(name, j, nlohmann::json::object(), "");
}

// blocksim.register(name, cls): `cls(**params)` makes a block (its parameters declared by
// the class's `params` defaults).
void register_type(const std::string& name, const py::object& cls, const py::dict& params,
                   const std::string& description) {
  std::vector<ParamSpec> specs;
  for (auto [k, v] : params) specs.push_back(param_of(py::str(k), v));
  // The class stays referenced for the process's lifetime: the registry outlives the
  // interpreter's objects at exit, when no reference may be released.
  PyObject* c = cls.ptr();
  Py_INCREF(c);
  BlockType t =
      detail::block_type(name, description.empty() ? "block written in Python" : description, std::move(specs),
                         BlockRole::other, [c, name](const Params& p) -> std::unique_ptr<Block> {
                           py::gil_scoped_acquire gil;
                           py::module_ json = py::module_::import("json");
                           py::dict kw = json.attr("loads")(p.values().dump());
                           try {
                             return std::make_unique<PythonBlock>(py::handle(c)(**kw), name);
                           } catch (py::error_already_set& e) {
                             throw InputError("Python block " + name + ": " + e.what());
                           }
                         });
  t.origin = "Python";
  registry().add(std::move(t));
}

// The Python block types a diagram uses (sweeps refuse them: they run on several threads).
std::vector<std::string> python_types(const CompiledDiagram& d) {
  std::vector<std::string> out;
  for (int b = 0; b < d.num_blocks(); ++b)
    if (const auto* p = dynamic_cast<const PythonBlock*>(&d.block(b)))
      if (std::find(out.begin(), out.end(), p->type_name()) == out.end()) out.push_back(p->type_name());
  return out;
}

// A loaded diagram and how it was loaded (a run with another log list loads it again).
struct Diagram {
  std::string file;  // as given, or "<text>"
  std::optional<std::string> text;
  LoadOptions options;
  std::shared_ptr<LoadedDiagram> loaded;

  void load() {
    loaded = std::make_shared<LoadedDiagram>(text ? load_diagram_text(*text, registry(), file, options)
                                                  : load_diagram(file, registry(), options));
  }
};

// A run's rows and statistics; numpy arrays view its vectors and keep it alive.
struct Result {
  SimulationResult r;
  LogLayout layout;
  std::string stats_text;        // stats.json's content
  std::string final_state_text;  // final_state.json's
  bool interrupted = false;
};

std::vector<ValueOverride> overrides_of(const py::dict& set) {
  std::vector<ValueOverride> out;
  py::module_ json = py::module_::import("json");
  for (auto [k, v] : set) {
    const std::string name = py::str(k);
    const std::string text = py::str(json.attr("dumps")(v, py::arg("allow_nan") = true));
    nlohmann::json value = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (value.is_discarded()) throw py::value_error("set[\"" + name + "\"]: not a JSON value");
    out.push_back({name, value});
  }
  return out;
}

Diagram load(const std::optional<std::string>& path, const std::optional<std::string>& text, const std::string& name,
             const py::dict& set, const std::vector<std::string>& include_path) {
  Diagram d;
  d.file = path ? *path : name;
  d.text = text;
  d.options.set = overrides_of(set);
  for (const auto& p : include_path) d.options.include_paths.emplace_back(p);
  d.load();
  return d;
}

// The run's settings: the diagram's with the keyword arguments applied (the CLI's
// --solver, --rtol, ... as solver=, rtol=, ...); a problem names the keyword.
SimulationSettings settings_of(const Diagram& d, const py::dict& kw) {
  SettingsOverrides o;
  const std::vector<std::pair<const char*, std::optional<double> SettingsOverrides::*>> numbers = {
      {"rtol", &SettingsOverrides::rtol},
      {"atol", &SettingsOverrides::atol},
      {"t_start", &SettingsOverrides::t_start},
      {"t_final", &SettingsOverrides::t_final},
      {"dt", &SettingsOverrides::dt},
      {"max_step", &SettingsOverrides::max_step},
      {"initial_step", &SettingsOverrides::initial_step},
      {"output_interval", &SettingsOverrides::output_interval},
      {"state_limit", &SettingsOverrides::state_limit}};
  const std::vector<std::pair<const char*, std::optional<std::string> SettingsOverrides::*>> strings = {
      {"solver", &SettingsOverrides::solver},
      {"jacobian", &SettingsOverrides::jacobian},
      {"linear_solver", &SettingsOverrides::linear_solver}};
  for (auto [k, v] : kw) {
    const std::string key = py::str(k);
    if (v.is_none()) continue;
    bool known = false;
    for (const auto& [name, member] : numbers)
      if (key == name) {
        if (!py::isinstance<py::int_>(v) && !py::isinstance<py::float_>(v))
          throw py::type_error(key + "= must be a number, got " +
                               std::string(py::str(py::type::of(v).attr("__name__"))));
        o.*member = v.cast<double>();
        known = true;
      }
    for (const auto& [name, member] : strings)
      if (key == name) {
        if (!py::isinstance<py::str>(v)) throw py::type_error(key + "= must be a string");
        o.*member = v.cast<std::string>();
        known = true;
      }
    if (key == "max_steps") {
      if (!py::isinstance<py::int_>(v)) throw py::type_error("max_steps= must be a whole number");
      o.max_steps_text = std::string(py::str(v));
      known = true;
    }
    if (!known) {
      std::string list;
      for (const auto& [name, m] : numbers) list += std::string(list.empty() ? "" : ", ") + name;
      for (const auto& [name, m] : strings) list += std::string(", ") + name;
      throw py::type_error("run() got an unexpected keyword argument '" + key + "' (settings: " + list +
                           ", max_steps)");
    }
  }
  SimulationSettings s = d.loaded->spec.simulation;
  Diagnostics diags, named;
  o.apply(s, diags);
  for (const auto& item : diags.items()) {  // "--t-final" -> "t_final="
    std::string where = item.path;
    if (where.starts_with("--")) {
      where = where.substr(2);
      std::replace(where.begin(), where.end(), '-', '_');
      where += "=";
    }
    named.error(where, item.message);
  }
  if (!named.empty()) throw InputError(d.file, named);
  return s;
}

// Runs `work` on a thread of its own with the GIL released, checking for Python signals
// meanwhile; a signal's exception (KeyboardInterrupt) stops the run through `stop`.
// Returns whether the run was interrupted; rethrows what `work` threw.
template <class Work>
bool run_interruptibly(StopSource& stop, Work&& work) {
  std::mutex m;
  std::condition_variable cv;
  bool done = false, interrupted = false;
  std::exception_ptr failure;
  {
    py::gil_scoped_release release;
    std::thread worker([&] {
      try {
        work();
      } catch (...) {
        failure = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(m);
      done = true;
      cv.notify_one();
    });
    std::unique_lock<std::mutex> lock(m);
    while (!cv.wait_for(lock, std::chrono::milliseconds(50), [&] { return done; })) {
      if (interrupted) continue;
      lock.unlock();
      {
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) {
          PyErr_Clear();  // raised again by the Python layer, with the result
          interrupted = true;
          stop.request_stop();
        }
      }
      lock.lock();
    }
    lock.unlock();
    worker.join();
  }
  if (failure) std::rethrow_exception(failure);
  return interrupted;
}

// Room for the rows a run will log (its output grid, and some event rows), reserved before
// it starts: the rows then never move, and a growing vector's copy (twice the rows'
// memory at its peak) is avoided. Pages reserved and not written cost no memory. Beyond
// 4 GiB the vectors grow as they must.
void reserve_rows(SimulationResult& rows, const SimulationSettings& s, std::size_t width) {
  const double grid = s.output_times.empty() ? (s.t_final - s.t_start) / s.effective_output_interval()
                                             : static_cast<double>(s.output_times.size());
  const double n = grid * 1.05 + 1024;
  if (!(n * static_cast<double>(width + 2) * sizeof(double) < 4.0 * (1 << 30))) return;
  const auto k = static_cast<std::size_t>(n);
  rows.times.reserve(k);
  rows.kinds.reserve(k);
  rows.values.reserve(k * width);
}

std::shared_ptr<Result> run(Diagram& d, const py::dict& kw, const std::optional<std::vector<std::string>>& log,
                            const std::optional<std::string>& out, const std::vector<std::string>& formats,
                            const std::optional<std::string>& compression, bool progress,
                            const std::optional<std::string>& initial_state, const std::string& initial_state_name) {
  if (log) {  // another log list: the diagram loaded again with it
    Diagram again = d;
    again.options.log = std::vector<LogSpec>{};
    for (const auto& s : *log) again.options.log->push_back(parse_log_entry(s, "log="));
    again.load();
    return run(again, kw, std::nullopt, out, formats, compression, progress, initial_state, initial_state_name);
  }
  SimulationSettings settings = settings_of(d, kw);
  const LoadedDiagram& ld = *d.loaded;
  if (initial_state) {  // a saved state's JSON text (blocksim.Diagram.run reads files and Results)
    Diagnostics diags;
    auto start = std::make_shared<SavedState>();
    read_saved_state(*initial_state, *ld.diagram, *start, diags);
    if (!diags.empty()) throw InputError(initial_state_name, diags);
    settings.start = std::move(start);
  }
  RunDescription desc = describe_run(ld, d.file, settings, {}, formats, compression, "formats=", "compression=");
  auto res = std::make_shared<Result>();
  res->layout = LogLayout::of(*ld.diagram);
  SimulationResult rows;
  reserve_rows(rows, settings, res->layout.columns.size());
  MemorySink memory(rows);
  StopSource stop;
  // The command line's progress line, on the process's stderr (a terminal's, not a
  // notebook's), from the start.
  ProgressSink progress_line(std::cerr, 0.0);
  SinkList memory_and_progress;
  memory_and_progress.add(memory);
  if (progress) memory_and_progress.add(progress_line);
  std::optional<ResultsFolder> folder;
  if (out) {
    std::error_code ec;
    if (fs::exists(*out, ec) && !fs::is_directory(*out, ec))
      throw InputError("out=: " + *out + " exists and is not a folder");
    folder.emplace(*out, desc);
    folder->add_sink(memory);
  }
  res->interrupted = run_interruptibly(stop, [&] {
    if (folder) {
      res->r = simulate(*ld.diagram, settings, folder->sink(progress ? &progress_line : nullptr), stop);
      folder->finish(res->r);
    } else {
      res->r = simulate(*ld.diagram, settings, memory_and_progress, stop);
    }
  });
  res->r.columns = std::move(rows.columns);
  res->r.times = std::move(rows.times);
  res->r.kinds = std::move(rows.kinds);
  res->r.values = std::move(rows.values);
  res->stats_text = stats_json(&res->r, desc).dump();
  res->final_state_text = res->r.final_state.dump();
  return res;
}

// A read-only array over `n` elements of a Result's memory, keeping the Result alive.
py::array view(const std::shared_ptr<Result>& owner, const double* data, std::vector<py::ssize_t> shape,
               std::vector<py::ssize_t> strides) {
  py::array a(py::dtype::of<double>(), std::move(shape), std::move(strides), data, py::cast(owner));
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

py::array signal(const std::shared_ptr<Result>& res, const std::string& name) {
  const SimulationResult& r = res->r;
  const auto rows = static_cast<py::ssize_t>(r.times.size());
  const auto row_bytes = static_cast<py::ssize_t>(r.columns.size() * sizeof(double));
  for (const auto& s : res->layout.signals)
    if (s.name == name) {
      const double* first = r.values.empty() ? nullptr : r.values.data() + s.first;
      if (s.width == 1) return view(res, first, {rows}, {row_bytes});
      return view(res, first, {rows, s.width}, {row_bytes, static_cast<py::ssize_t>(sizeof(double))});
    }
  std::string known;
  for (const auto& s : res->layout.signals) known += (known.empty() ? "" : ", ") + s.name;
  throw py::key_error("no logged signal \"" + name + "\" (logged: " + known + ")");
}

// A sweep of the diagram file `d` with the spec given as JSON text (the spec file's form:
// grid, random, samples, seed, metrics, keep), written into `out` as `blocksim sweep` does;
// returns the outcome's counts (the Python layer reads summary.csv).
py::dict sweep(const Diagram& d, const std::string& spec_text, const std::string& out, int jobs, bool resume) {
  if (d.text) throw py::value_error("sweep() runs a diagram file: this one was loaded from text (loads())");
  if (const auto py_types = python_types(*d.loaded->diagram); !py_types.empty())
    throw py::value_error("sweep() cannot run blocks written in Python (" + py_types.front() +
                          "): a sweep runs on several threads at once; run the diagram in a loop instead");
  Diagnostics diags;
  SweepSpec spec = parse_sweep_spec(nlohmann::json::parse(spec_text), "sweep()", diags);
  if (diags.empty()) check_sweep_spec(spec, diags);
  if (!diags.empty()) throw InputError("sweep()", diags);
  SweepOptions opt;
  opt.diagram = d.file;
  opt.load = d.options;
  opt.load.log.reset();
  opt.jobs = jobs > 0 ? jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  opt.out = out;
  opt.resume = resume;
  StopSource stop;
  opt.stop = stop;
  SweepOutcome o;
  const bool interrupted = run_interruptibly(stop, [&] { o = run_sweep(spec, registry(), opt); });
  py::dict r;
  r["runs"] = o.runs_selected;
  r["done"] = o.done;
  r["failed"] = o.failed;
  r["resumed"] = o.resumed;
  r["complete"] = o.complete;
  r["interrupted"] = interrupted;
  r["wall"] = o.wall;
  r["jobs"] = o.jobs_started;
  return r;
}

py::array_t<double> matrix(const Eigen::MatrixXd& m) {  // a copy, C order
  py::array_t<double> a({m.rows(), m.cols()});
  auto v = a.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) v(i, j) = m(i, j);
  return a;
}

// `blocksim linearize`: the model about the point of the run at t (default t_start), as
// its JSON (the CLI's linearization.json) and A, B, C, D, x as arrays.
py::tuple linearize(const Diagram& d, const py::dict& kw, const std::optional<double>& t,
                    const std::vector<std::string>& inputs, const std::vector<std::string>& outputs,
                    const std::optional<std::vector<double>>& state, bool trim) {
  const SimulationSettings settings = settings_of(d, kw);
  const double at = t.value_or(settings.t_start);
  if (!(at >= settings.t_start && at <= settings.t_final))
    throw InputError("t=: " + fmt_number(at) + " is outside [t_start, t_final] = [" + fmt_number(settings.t_start) +
                     ", " + fmt_number(settings.t_final) + "]");
  const CompiledDiagram& cd = *d.loaded->diagram;
  const auto in = resolve_scalar_signals(cd, inputs, "inputs=");
  const auto out = resolve_scalar_signals(cd, outputs, "outputs=");
  OperatingPoint point;
  point.trim = trim;
  if (state) point.state = Eigen::Map<const Eigen::VectorXd>(state->data(), static_cast<Eigen::Index>(state->size()));
  LinearModel model;
  {
    py::gil_scoped_release release;
    model = linearize_at(cd, settings, at, in, out, point);
  }
  Eigen::MatrixXd x = model.x;
  return py::make_tuple(model.to_json().dump(), matrix(model.A), matrix(model.B), matrix(model.C), matrix(model.D),
                        matrix(x).attr("reshape")(-1));
}

// `blocksim stiffness --json`: the Jacobian's eigenvalues along a reference run.
std::string stiffness(const Diagram& d, const py::dict& kw, const std::vector<double>& times,
                      const std::string& reference) {
  const SimulationSettings settings = settings_of(d, kw);
  const SolverConfig ref = parse_solver_config(reference, settings, "reference=");
  SimulationSettings rs = settings;
  rs.solver = ref.settings;
  const auto at = times.empty() ? default_stiffness_times(settings) : times;
  for (double t : at)
    if (!(t > settings.t_start && t <= settings.t_final))
      throw InputError("times=: " + fmt_number(t) + " is outside (t_start, t_final]");
  py::gil_scoped_release release;
  return stiffness_report(*d.loaded->diagram, rs, at).to_json().dump();
}

// `blocksim compare`'s report (compare.json) of `solvers` against `reference` (default as
// the CLI chooses it); Ctrl-C stops it.
py::tuple compare(const Diagram& d, const py::dict& kw, const std::vector<std::string>& solvers,
                  std::optional<std::string> reference, const std::vector<std::string>& signals,
                  double inaccurate_above) {
  const SimulationSettings settings = settings_of(d, kw);
  const CompiledDiagram& cd = *d.loaded->diagram;
  std::vector<SolverConfig> configs;
  for (const auto& s : solvers) configs.push_back(parse_solver_config(s, settings, "solvers="));
  if (!reference) {
    const std::string r = sampled_reference(cd, settings);
    reference = r.empty() ? std::string(kCompareReference) : r;
  }
  const SolverConfig ref = parse_solver_config(*reference, settings, "reference=");
  const LoadedDiagram& ld = *d.loaded;
  const ReferenceSolution* known =
      ld.spec.reference.given() && ld.spec.reference.t == settings.t_final ? &ld.spec.reference : nullptr;
  StopSource stop;
  Comparison c;
  const bool interrupted =
      run_interruptibly(stop, [&] { c = compare_solvers(cd, settings, ref, configs, signals, stop, known); });
  c.inaccurate_above = inaccurate_above;
  return py::make_tuple(c.to_json().dump(), interrupted);
}

std::string block_types_json() {
  std::ostringstream os;
  print_block_types(registry(), "", /*as_json=*/true, os);
  return os.str();
}

// InputError -> blocksim.DiagramError(message, problems) with each problem's JSON path.
void translate_input_error(const InputError& e) {
  py::list problems;
  for (const auto& item : e.diagnostics().items()) problems.append(py::make_tuple(item.path, item.message));
  py::object cls = py::module_::import("blocksim._errors").attr("DiagramError");
  py::object exc = cls(e.what(), problems);
  PyErr_SetObject(cls.ptr(), exc.ptr());
}

}  // namespace
}  // namespace blocksim::python

PYBIND11_MODULE(_core, m) {
  using namespace blocksim::python;
  m.doc() = "blocksim's engine (use the blocksim package, not this module)";
  py::register_exception_translator(
      [](std::exception_ptr p) {  // NOLINT(performance-unnecessary-value-param): pybind11's signature
        try {
          if (p) std::rethrow_exception(p);
        } catch (const blocksim::InputError& e) {
          translate_input_error(e);
        }
      });
  py::class_<Diagram>(m, "Diagram", "A loaded diagram (blocksim.Diagram wraps it)")
      .def_property_readonly("file", [](const Diagram& d) { return d.file; })
      .def_property_readonly("name", [](const Diagram& d) { return d.loaded->spec.name; })
      .def_property_readonly("signals",
                             [](const Diagram& d) {
                               std::vector<std::string> names;
                               for (const auto& s : blocksim::LogLayout::of(*d.loaded->diagram).signals)
                                 names.push_back(s.name);
                               return names;
                             })
      .def_property_readonly("num_states", [](const Diagram& d) { return d.loaded->diagram->size(); })
      .def("run", &run, "Runs the diagram (blocksim.Diagram.run documents it)", py::arg("settings"), py::arg("log"),
           py::arg("out"), py::arg("formats"), py::arg("compression"), py::arg("progress"), py::arg("initial_state"),
           py::arg("initial_state_name"));
  py::class_<Result, std::shared_ptr<Result>>(m, "Result", "A run's rows and stats (blocksim.Result wraps it)")
      .def_property_readonly("t",
                             [](const std::shared_ptr<Result>& r) {
                               return view(r, r->r.times.data(), {static_cast<py::ssize_t>(r->r.times.size())},
                                           {static_cast<py::ssize_t>(sizeof(double))});
                             })
      .def("signal", &signal, "A logged signal's values as a read-only view (rows, or rows x width)")
      .def_property_readonly(
          "values",
          [](const std::shared_ptr<Result>& r) {
            const auto w = static_cast<py::ssize_t>(r->r.columns.size());
            return view(r, r->r.values.data(), {static_cast<py::ssize_t>(r->r.times.size()), w},
                        {w * static_cast<py::ssize_t>(sizeof(double)), static_cast<py::ssize_t>(sizeof(double))});
          })
      .def_property_readonly("signals",
                             [](const Result& r) {
                               std::vector<std::string> names;
                               for (const auto& s : r.layout.signals) names.push_back(s.name);
                               return names;
                             })
      .def_property_readonly("columns", [](const Result& r) { return r.r.columns; })
      .def_property_readonly("event_kinds",
                             [](const Result& r) {
                               std::vector<int> k;
                               k.reserve(r.r.kinds.size());
                               for (auto x : r.r.kinds) k.push_back(static_cast<int>(x));
                               return k;
                             })
      .def_property_readonly("stats_json", [](const Result& r) { return r.stats_text; })
      .def_property_readonly("final_state_json", [](const Result& r) { return r.final_state_text; })
      .def_property_readonly("complete", [](const Result& r) { return r.r.complete; })
      .def_property_readonly("reason", [](const Result& r) { return r.r.failure; })
      .def_property_readonly("interrupted", [](const Result& r) { return r.interrupted; })
      .def_property_readonly("events", [](const Result& r) {
        py::list l;
        for (const auto& e : r.r.events) l.append(py::make_tuple(e.block, e.kind, e.count));
        return l;
      });
  m.def("linearize", &linearize, "blocksim linearize: (json, A, B, C, D, x)", py::arg("diagram"), py::arg("settings"),
        py::arg("t"), py::arg("inputs"), py::arg("outputs"), py::arg("state"), py::arg("trim"));
  m.def("stiffness", &stiffness, "blocksim stiffness --json, as text", py::arg("diagram"), py::arg("settings"),
        py::arg("times"), py::arg("reference") = std::string(blocksim::kStiffnessReference));
  m.def("compare", &compare, "blocksim compare: (compare.json text, interrupted)", py::arg("diagram"),
        py::arg("settings"), py::arg("solvers"), py::arg("reference"), py::arg("signals"), py::arg("inaccurate_above"));
  m.def("load", &load, "Loads and checks a diagram file (path) or text", py::arg("path"), py::arg("text"),
        py::arg("name"), py::arg("set"), py::arg("include_path"));
  m.def("block_types_json", &block_types_json, "blocksim blocks --json, as text");
  m.def("register_type", &register_type, "Adds a Python block type to the registry", py::arg("name"), py::arg("cls"),
        py::arg("params"), py::arg("description"));
  m.def("sweep", &sweep, "blocksim sweep into a folder; the outcome's counts", py::arg("diagram"), py::arg("spec"),
        py::arg("out"), py::arg("jobs"), py::arg("resume"));
}
