#include "framework/sweep/sweep_runner.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <system_error>
#include <thread>

#include "framework/loader/diagram_loader.hpp"
#include "framework/core/file_digest.hpp"
#include "framework/loader/overrides.hpp"
#include "framework/output/h5_file.hpp"
#include "framework/output/results_folder.hpp"
#include "framework/core/params.hpp"
#include "framework/solve/simulator.hpp"
#include "framework/sweep/metrics.hpp"

namespace blocksim {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

const char* const kRunColumns[] = {"success", "failure", "t_reached", "steps", "rhs_evals", "events"};

// Shortest text that reads back as the same double; "" for NaN (no value), "inf", "-inf".
std::string number_text(double v) {
  if (std::isnan(v)) return "";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  return std::string(buf, std::to_chars(buf, buf + sizeof buf, v).ptr);
}

// One CSV field (RFC 4180): control characters become spaces (a row is one line), and a
// field with a comma or a quote is quoted.
std::string csv_field(const std::string& s) {
  std::string f = s;
  for (char& c : f)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = ' ';
  if (f.find_first_of(",\"") == std::string::npos) return f;
  std::string q = "\"";
  for (char c : f) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// The fields of one CSV line (quoted fields as written by csv_field).
std::vector<std::string> csv_split(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

std::string join_header(const std::vector<std::string>& columns) {
  std::string h;
  for (const auto& c : columns) h += (h.empty() ? "" : ",") + csv_field(c);
  return h;
}

// A summary file's rows: index -> line (without the newline). A last line without its
// newline (a process killed while writing it) is not a row.
struct SummaryText {
  std::string header;
  std::map<long, std::string> rows;
};

// A sweep's own file read whole (read_regular_file), a problem with it an input error
// (the folder given is not a sweep's, or a FIFO stands there). False: nothing there.
bool read_sweep_file(const fs::path& file, std::string& text) {
  try {
    return read_regular_file(file, text);
  } catch (const OutputError& e) {
    throw InputError(e.what());
  }
}

SummaryText read_summary(const fs::path& file) {
  SummaryText s;
  std::string text;  // a regular file only: a FIFO would block the read forever
  if (!read_sweep_file(file, text)) throw InputError(file.string() + ": cannot be read (no such file)");
  std::size_t pos = 0;
  bool first = true;
  while (pos < text.size()) {
    const auto nl = text.find('\n', pos);
    if (nl == std::string::npos) break;  // an unfinished last line
    std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    if (first) {
      s.header = line;
      first = false;
      continue;
    }
    if (line.empty()) continue;
    long run = -1;
    const auto comma = line.find(',');
    const auto res =
        std::from_chars(line.data(), line.data() + (comma == std::string::npos ? line.size() : comma), run);
    if (res.ec != std::errc() || run < 0)
      throw InputError(file.string() + ": a row does not start with a run index: \"" + safe_snippet(line, 60) + "\"");
    s.rows[run] = line;
  }
  if (first) throw InputError(file.string() + ": has no header line");
  return s;
}

std::map<long, double> read_timings(const fs::path& file) {
  std::map<long, double> t;
  std::string text;
  read_sweep_file(file, text);
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    const auto f = csv_split(line);
    if (f.size() != 2) continue;
    char* end = nullptr;
    const long run = std::strtol(f[0].c_str(), &end, 10);
    t[run] = std::strtod(f[1].c_str(), nullptr);
  }
  return t;
}

// The summary columns that hold text: those of the text axes, whose values are strings in
// the spec as sweep.json records it.
std::set<std::string> text_columns(const json& spec) {
  std::set<std::string> c;
  if (spec.is_object() && spec.contains("grid") && spec["grid"].is_array())
    for (const auto& a : spec["grid"])
      if (a.is_object() && a.contains("name") && a["name"].is_string() && a.contains("values") &&
          a["values"].is_array() && !a["values"].empty() && a["values"][0].is_string())
        c.insert(a["name"].get<std::string>());
  return c;
}

// summary.csv sorted, summary.h5 and timings.csv, each written whole (atomically). `spec` is
// the sweep's spec as sweep.json records it (it says which columns hold text).
void write_summary_files(const fs::path& dir, const std::vector<std::string>& columns, const SummaryText& s,
                         const std::map<long, double>& timings, const json& spec) {
  std::string text = s.header + "\n";
  for (const auto& [run, line] : s.rows) text += line + "\n";
  write_file_atomically(dir / "summary.csv", text);
  std::string tt = "run,wall_time_s\n";
  for (const auto& [run, w] : timings)
    if (s.rows.count(run)) tt += std::to_string(run) + "," + number_text(w) + "\n";
  write_file_atomically(dir / "timings.csv", tt);

  // The HDF5 file: a 1-D dataset per column; "run", "steps", "rhs_evals", "events" and
  // "success" as integers, "failure" and text axes as strings, everything else as doubles
  // (NaN: none).
  H5File h(dir / "summary.h5");
  const std::set<std::string> ints = {"run", "success", "steps", "rhs_evals", "events"};
  std::set<std::string> texts = text_columns(spec);
  texts.insert("failure");
  std::vector<std::vector<std::string>> fields;
  for (const auto& [run, line] : s.rows) fields.push_back(csv_split(line));
  for (std::size_t c = 0; c < columns.size(); ++c) {
    std::string name = columns[c];
    std::replace(name.begin(), name.end(), '/', '|');
    auto field = [&](std::size_t r) -> const std::string& {
      static const std::string none;
      return c < fields[r].size() ? fields[r][c] : none;
    };
    if (texts.count(columns[c])) {
      std::vector<std::string> v;
      for (std::size_t r = 0; r < fields.size(); ++r) v.push_back(field(r));
      h.strings(name, v);
    } else if (ints.count(columns[c])) {
      std::vector<std::int64_t> v;
      for (std::size_t r = 0; r < fields.size(); ++r) v.push_back(std::strtoll(field(r).c_str(), nullptr, 10));
      h.column(name, v);
    } else {
      std::vector<double> v;
      for (std::size_t r = 0; r < fields.size(); ++r)
        v.push_back(field(r).empty() ? std::nan("") : std::strtod(field(r).c_str(), nullptr));
      h.column(name, v);
    }
  }
  h.strings("columns", columns);
  h.commit();
}

// Which of a sweep's source files differ between two lists of them (sweep.json's
// "sources"): "PATH was edited", "PATH is new", "PATH is no longer read".
std::string changed_source(const json& before, const json& now) {
  auto find = [](const json& list, const json& path) -> const json* {
    if (!list.is_array()) return nullptr;
    for (const auto& e : list)
      if (e.is_object() && e.contains("path") && e["path"] == path) return &e;
    return nullptr;
  };
  if (now.is_array())
    for (const auto& e : now) {
      const json* b = find(before, e["path"]);
      if (!b) return e["path"].get<std::string>() + " is read now and was not then";
      if ((*b).value("sha256", "") != e.value("sha256", "")) return e["path"].get<std::string>() + " was edited";
    }
  if (before.is_array())
    for (const auto& e : before)
      if (e.is_object() && e.contains("path") && e["path"].is_string() && !find(now, e["path"]))
        return e["path"].get<std::string>() + " is no longer read";
  return "the sweep.json of the earlier sweep does not list its files";
}

std::string spec_digest(const json& spec) { return sha256_hex(spec.dump()); }

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string first_problem(const InputError& e) {
  if (!e.diagnostics().empty()) {
    const auto& d = e.diagnostics().items().front();
    std::string s = (d.path.empty() ? "" : d.path + ": ") + d.message;
    if (e.diagnostics().size() > 1) s += " (and " + std::to_string(e.diagnostics().size() - 1) + " more)";
    return s;
  }
  std::string s = e.what();
  while (!s.empty() && s.back() == '\n') s.pop_back();
  return s;
}

}  // namespace

int SummaryTable::column(const std::string& name) const {
  const auto it = std::find(columns.begin(), columns.end(), name);
  return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
}

SummaryTable read_summary_table(const fs::path& csv) {
  const SummaryText s = read_summary(csv);
  SummaryTable t;
  t.columns = csv_split(s.header);
  for (const auto& [run, line] : s.rows) t.rows.push_back(csv_split(line));
  return t;
}

std::pair<long, long> parse_shard(const std::string& text) {
  auto number = [&](const std::string& s, const char* what) {
    long v = -1;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size())
      throw InputError(std::string("--shard ") + text + ": " + what + " \"" + s + "\" is not a whole number");
    return v;
  };
  long k = 0, n = 0;
  if (text == "slurm") {
    const char* id = std::getenv("SLURM_ARRAY_TASK_ID");
    const char* count = std::getenv("SLURM_ARRAY_TASK_COUNT");
    if (!id || !count)
      throw InputError(
          "--shard slurm: SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT are not set (is this a Slurm job "
          "array task? submit with sbatch --array=0-(N-1))");
    const char* min = std::getenv("SLURM_ARRAY_TASK_MIN");
    k = number(id, "SLURM_ARRAY_TASK_ID") - (min ? number(min, "SLURM_ARRAY_TASK_MIN") : 0);
    n = number(count, "SLURM_ARRAY_TASK_COUNT");
  } else {
    const auto slash = text.find('/');
    if (slash == std::string::npos) throw InputError("--shard " + text + ": expected K/N (0 <= K < N) or slurm");
    k = number(text.substr(0, slash), "K");
    n = number(text.substr(slash + 1), "N");
  }
  if (n < 1 || k < 0 || k >= n)
    throw InputError("--shard " + text + ": the shard index must be in 0 .. N-1 for N >= 1 (got " + std::to_string(k) +
                     " of " + std::to_string(n) + ")");
  return {k, n};
}

namespace {

// One sweep, in phases: the base diagram and its log list, the axes checked, the summary's
// columns, the folder opened (or resumed), the runs on the job threads, the files finished.
class SweepRun {
 public:
  SweepRun(const SweepSpec& spec, const BlockRegistry& registry, const SweepOptions& opt)
      : spec_(spec), registry_(registry), opt_(opt), problems_(opt.problems), t0_(std::chrono::steady_clock::now()) {
    out_.runs_total = spec.total_runs();
  }

  SweepOutcome run() {
    load_base();
    check_axes();
    choose_columns();
    open_folder();
    run_all();
    finish();
    return out_;
  }

 private:
  // The overrides of run i: the spec's "set", then --set, then the axes.
  std::vector<ValueOverride> run_overrides(long run) const {
    std::vector<ValueOverride> o = spec_.set;
    o.insert(o.end(), opt_.load.set.begin(), opt_.load.set.end());
    const std::vector<ValueOverride> all = spec_.overrides(run);
    o.insert(o.end(), all.begin() + static_cast<std::ptrdiff_t>(spec_.set.size()), all.end());
    return o;
  }

  // The base diagram (no axis values): it must load, and its logged columns decide the
  // metrics' columns. Summary-only sweeps log just the metrics' signals.
  void load_base();
  // Every name an axis sets must resolve: each axis alone must load with one of its values
  // (a grid axis: one of its first ten; a random axis: its distribution's centre). A value
  // a block refuses is that run's failure, not the sweep's; a name no value can make
  // work stops the sweep before it starts.
  void check_axes();
  std::string spec_name() const { return spec_.file.empty() ? std::string("sweep") : spec_.file; }
  void choose_columns();
  // The folder: locked, sweep.json first (incomplete), the rows kept from before (--resume)
  // read back, the files opened for appending rows as they come.
  void open_folder();
  // The sweep.json blocksim wrote in the folder earlier ({} when there is none); refuses
  // files at a sweep's names that blocksim did not write.
  json read_old_info() const;
  void resume_or_clear(const json& old_info);
  // Runs the runs not done yet on the job threads.
  void run_all();
  // The worker of a job thread: takes runs from the queue until it is empty.
  void worker();
  // One run: its summary row (without the newline).
  std::string run_one(long run, bool& failed, bool& interrupted) const;
  void finish();

  const SweepSpec& spec_;
  const BlockRegistry& registry_;
  const SweepOptions& opt_;
  Diagnostics problems_;  // of the spec: the options' and those the diagram shows
  const std::chrono::steady_clock::time_point t0_;
  SweepOutcome out_;
  LoadOptions base_;
  std::vector<std::string> metric_cols_;
  std::string header_;
  std::optional<FolderLock> lock_;
  json info_;
  fs::path summary_path_;
  SummaryText summary_;
  std::map<long, double> timings_;
  std::FILE* append_ = nullptr;
  std::FILE* append_t_ = nullptr;
  std::vector<long> todo_;
  std::mutex mu_;
  std::atomic<long> next_{0};
  SweepProgress progress_{};
  std::string write_error_;
  int width_ = 6;
};

void SweepRun::load_base() {
  const SweepSpec& spec = spec_;
  const SweepOptions& opt = opt_;
  LoadOptions& base = base_;
  base = opt.load;
  if (!base.file_cache) base.file_cache = std::make_shared<DiagramFileCache>();  // read once, for every run
  base.set = spec.set;
  base.set.insert(base.set.end(), opt.load.set.begin(), opt.load.set.end());
  Diagnostics diags;
  DiagramSpec written = read_diagram_file(opt.diagram, diags, base.file_cache.get());
  // The spec's own problems first when the diagram does not load either.
  if (!diags.empty()) throw problems_.empty() ? InputError(opt.diagram, diags) : InputError(spec_name(), problems_);
  std::optional<LoadedDiagram> loaded;
  try {
    loaded.emplace(load_diagram(opt.diagram, registry_, base));
  } catch (const InputError&) {
    if (!problems_.empty()) throw InputError(spec_name(), problems_);
    throw;
  }
  const LoadedDiagram& probe = *loaded;
  std::set<std::string> bad_signals;
  {  // the metrics' signals, among every output of the diagram (they are logged for them)
    std::vector<std::string> every;
    const CompiledDiagram& cd = *probe.diagram;
    for (int b = 0; b < cd.num_blocks(); ++b)
      for (int i = 0; i < cd.block(b).num_outputs(); ++i)
        for (int e = 0; e < cd.block(b).output_port(i).size; ++e)
          every.push_back(cd.block_name(b) + "." + cd.block(b).output_port(i).name + "[" + std::to_string(e) + "]");
    for (const MetricSpec* m : metrics_without_signal(spec.metrics, every)) {
      problems_.error(m->where, missing_signal_message(*m));
      bad_signals.insert(m->signal);  // not logged: the axes are checked without it
    }
  }
  {
    std::vector<LogSpec> logs;
    std::set<std::string> have;
    if (spec.keep_signals)
      for (const auto& l : written.log) {
        logs.push_back(l);
        have.insert(l.signal);
      }
    if (!spec.keep_signals || !written.log.empty())
      for (const auto& m : spec.metrics) {
        const std::string port = m.signal.substr(0, m.signal.find('['));
        if (!bad_signals.count(m.signal) && have.insert(port).second)
          logs.push_back(LogSpec{port, Origin(JsonPath::raw(m.where)), 0});
      }
    if (!logs.empty() || !spec.keep_signals) base.log = logs;
  }
}

void SweepRun::check_axes() {
  const SweepSpec& spec = spec_;
  const SweepOptions& opt = opt_;
  const LoadOptions& base = base_;
  for (const auto* axes : {&spec.grid, &spec.random})
    for (const auto& a : *axes) {
      std::vector<double> candidates;
      if (!a.random)
        candidates.assign(a.values.begin(),
                          a.values.begin() + static_cast<std::ptrdiff_t>(std::min<std::size_t>(10, a.values.size())));
      else
        candidates.push_back(a.dist == Distribution::uniform  ? 0.5 * (a.a + a.b)
                             : a.dist == Distribution::normal ? a.a
                                                              : std::exp(a.a));
      std::string first_error;
      bool loads = false;
      for (double v : candidates) {
        LoadOptions lo = base;
        for (const auto& t : a.targets) lo.set.push_back({t.param, a.value_json(t, v)});
        try {
          load_diagram(opt.diagram, registry_, lo);
          loads = true;
          break;
        } catch (const InputError& e) {
          if (first_error.empty())
            first_error = std::string("with ") + a.name + " = " + a.value_text(v) + ":\n" + e.what();
        }
      }
      if (!loads)
        problems_.error(a.where, "axis \"" + a.name + "\": the diagram loads with none of " +
                                     (a.random ? std::string("its distribution's centre")
                                               : "its first " + std::to_string(candidates.size()) + " value(s)") +
                                     "; " + first_error);
    }
  if (!problems_.empty()) throw InputError(spec_name(), problems_);
}

void SweepRun::choose_columns() {
  const SweepSpec& spec = spec_;
  SweepOutcome& out = out_;
  const LoadedDiagram probe = load_diagram(opt_.diagram, registry_, base_);  // with the sweep's log list
  metric_cols_ = metric_columns(spec.metrics, probe.diagram->logged_columns());
  const std::vector<std::string>& metric_cols = metric_cols_;
  out.columns = {"run"};
  for (const auto* axes : {&spec.grid, &spec.random})
    for (const auto& a : *axes) out.columns.push_back(a.name);
  for (const char* c : kRunColumns) out.columns.push_back(c);
  out.columns.insert(out.columns.end(), metric_cols.begin(), metric_cols.end());
  // A wide signal's metric "a" makes columns a[0], a[1], ...: one of them can be the name of
  // another metric or axis. Found now, before any run, not by the HDF5 summary at the end.
  {
    std::set<std::string> seen;
    for (const auto& c : out.columns)
      if (!seen.insert(c).second)
        throw InputError("the summary would have two columns \"" + c + "\" (a metric of a wide signal makes columns " +
                         "NAME[0], NAME[1], ...; an axis or another metric has that name): rename one");
  }
  header_ = join_header(out.columns);
  const json spec_json = spec.to_json();
  info_ = {{"blocksim_version", BLOCKSIM_VERSION},
           {"spec", spec_json},
           {"spec_sha256", spec_digest(spec_json)},
           {"spec_file", spec.file},
           {"diagram",
            {{"file", opt_.diagram}, {"sha256", probe.spec.sources.empty() ? "" : probe.spec.sources.front().sha256}}},
           {"set", json::object()},
           {"runs_total", out.runs_total},
           {"shard", {{"index", opt_.shard_index}, {"count", opt_.shard_count}}},
           {"columns", out.columns},
           {"jobs", opt_.jobs},
           {"complete", false}};
  for (const auto& o : opt_.load.set) info_["set"][o.name] = o.value;
  info_["sources"] = probe.spec.sources;  // every file the diagram was made from, with its digest
}

void SweepRun::open_folder() {
  const SweepOptions& opt = opt_;
  std::error_code ec;
  fs::create_directories(opt.out, ec);
  if (!fs::is_directory(opt.out, ec)) throw OutputError("cannot create the folder " + opt.out.string());
  if (something_at(opt.out / ".blocksim-manifest") || something_at(opt.out / "stats.json"))
    throw OutputError(opt.out.string() +
                      " is a run's results folder (it holds .blocksim-manifest or stats.json): "
                      "the sweep's files would mix with the run's; choose another --out");
  lock_.emplace(opt.out);
  summary_path_ = opt.out / "summary.csv";
  summary_ = SummaryText{header_, {}};
  resume_or_clear(read_old_info());
  for (auto it = summary_.rows.begin(); it != summary_.rows.end();)  // rows of other shards are not ours
    it = (it->first % opt.shard_count != opt.shard_index || it->first >= out_.runs_total) ? summary_.rows.erase(it)
                                                                                          : std::next(it);
  write_file_atomically(opt.out / "sweep.json", info_.dump(2) + "\n");
  // Append as runs finish: the sorted file replaces this one at the end.
  write_summary_files(opt.out, out_.columns, summary_, timings_, info_["spec"]);
  append_ = open_for_append(summary_path_);
  try {
    append_t_ = open_for_append(opt.out / "timings.csv");
  } catch (...) {
    std::fclose(append_);
    throw;
  }
}

json SweepRun::read_old_info() const {
  const SweepOptions& opt = opt_;
  // A sweep's own files are those of a folder whose sweep.json blocksim wrote; anything at
  // those names in another folder is a user's, and the folder is refused rather than cleared.
  std::string old_info_text;
  json old_info;
  if (read_regular_file(opt.out / "sweep.json", old_info_text)) {
    old_info = json::parse(old_info_text, nullptr, false);
    if (!old_info.is_object() || !old_info.contains("spec_sha256") || !old_info.contains("blocksim_version"))
      throw OutputError(opt.out.string() + "/sweep.json was not written by a blocksim sweep: choose another --out");
  } else {
    for (const char* f : {"summary.csv", "summary.h5", "timings.csv"})
      if (something_at(opt.out / f))
        throw OutputError(opt.out.string() + " holds " + f +
                          " but no sweep.json: blocksim removes only the files "
                          "a sweep of its own wrote; move it away or choose another --out");
  }
  return old_info;
}

void SweepRun::resume_or_clear(const json& old) {
  const SweepOptions& opt = opt_;
  const json& info = info_;
  const fs::path& summary_path = summary_path_;
  if (opt.resume && something_at(summary_path)) {
    if (!old.is_object() || old.value("spec_sha256", "") != info["spec_sha256"] || old["shard"] != info["shard"] ||
        old["set"] != info["set"])
      throw InputError("--resume: " + opt.out.string() +
                       " holds another sweep (its sweep.json has a different spec, --set or "
                       "shard); run into another --out, or without --resume to start again");
    // The runs already in the summary were made from the files the sweep read then: each
    // of them (the diagram, its subsystems, plugins, URDFs, data files) must be unchanged.
    if (!old.contains("sources") || old["sources"] != info["sources"])
      throw InputError("--resume: the diagram or a file it reads changed since " + opt.out.string() + " was started (" +
                       changed_source(old.value("sources", json::array()), info["sources"]) +
                       "); the runs already there were made from the old files: run without --resume to start again");
    summary_ = read_summary(summary_path);
    if (summary_.header != header_)
      throw InputError("--resume: the columns of " + summary_path.string() + " differ from this sweep's");
    timings_ = read_timings(opt.out / "timings.csv");
  } else {
    for (const char* f : {"summary.csv", "summary.h5", "timings.csv", "sweep.json"}) ::unlink((opt.out / f).c_str());
  }
}

void SweepRun::run_all() {
  SweepOutcome& out = out_;
  const SweepOptions& opt = opt_;
  for (long i = opt.shard_index; i < out.runs_total; i += opt.shard_count) {
    ++out.runs_selected;
    if (summary_.rows.count(i))
      ++out.resumed;
    else
      todo_.push_back(i);
  }
  for (const auto& [run, line] : summary_.rows)
    if (csv_split(line).size() > spec_.grid.size() + spec_.random.size() + 1 &&
        csv_split(line)[spec_.grid.size() + spec_.random.size() + 1] == "0")
      ++out.failed;

  progress_ = SweepProgress{out.resumed, out.failed, out.runs_selected, 0};
  width_ = std::max<int>(6, static_cast<int>(std::to_string(out.runs_total - 1).size()));
  const int jobs = std::max(1, std::min<int>(opt.jobs, static_cast<int>(std::max<std::size_t>(1, todo_.size()))));
#if defined(__GLIBC__)
  // glibc gives a worker thread's heap back to the kernel whenever 128 KiB at its top are
  // free, which is after every run, and the next run faults the pages back in; a high
  // trim threshold keeps them (bench/README.md, section 5, measures the runs per second it
  // gains). The memory kept is what a run used anyway. Process-wide, and left so (a sweep
  // is what the process does).
  if (jobs > 1) mallopt(M_TRIM_THRESHOLD, 256 * 1024 * 1024);
#endif
  std::vector<std::thread> threads;
  // A thread that cannot be started (a memory or process limit) leaves its runs to the
  // others: every worker takes runs from the same queue until it is empty.
  for (int j = 1; j < jobs; ++j) {
    try {
      threads.emplace_back([this] { worker(); });
    } catch (const std::system_error&) {
      break;
    }
  }
  out.jobs = jobs;
  out.jobs_started = static_cast<int>(threads.size()) + 1;
  worker();
  for (auto& t : threads) t.join();
  std::fclose(append_);
  std::fclose(append_t_);
  if (!write_error_.empty()) throw OutputError(write_error_);
}

void SweepRun::worker() {
  while (!opt_.stop.stop_requested()) {
    const long k = next_.fetch_add(1);
    if (k >= static_cast<long>(todo_.size())) return;
    const long run = todo_[static_cast<std::size_t>(k)];
    const auto r0 = std::chrono::steady_clock::now();
    bool failed = false, interrupted = false;
    const std::string line = run_one(run, failed, interrupted);
    if (interrupted) return;  // not a result
    const double wall = seconds_since(r0);
    std::lock_guard<std::mutex> g(mu_);
    const std::string row = line + "\n";
    const std::string trow = std::to_string(run) + "," + number_text(wall) + "\n";
    if (std::fwrite(row.data(), 1, row.size(), append_) != row.size() || std::fflush(append_) != 0 ||
        std::fwrite(trow.data(), 1, trow.size(), append_t_) != trow.size() || std::fflush(append_t_) != 0)
      write_error_ = "cannot write " + summary_path_.string();
    summary_.rows[run] = line;
    timings_[run] = wall;
    ++out_.done;
    ++progress_.done;
    if (failed) {
      ++out_.failed;
      ++progress_.failed;
    }
    progress_.wall = seconds_since(t0_);
    if (opt_.progress) opt_.progress(progress_);
  }
}

std::string SweepRun::run_one(long run, bool& failed, bool& interrupted) const {
  const SweepSpec& spec = spec_;
  const SweepOptions& opt = opt_;
  const std::vector<std::string>& metric_cols = metric_cols_;
  const int width = width_;
  const std::vector<double> values = spec.values(run);
  std::string failure;
  SimulationResult r;
  std::vector<double> metric_values;
  try {
    LoadOptions lo = base_;
    lo.set = run_overrides(run);
    LoadedDiagram d = load_diagram(opt.diagram, registry_, lo);
    if (metric_columns(spec.metrics, d.diagram->logged_columns()) != metric_cols)
      throw InputError("the metrics' signals have other sizes in this run than in the nominal diagram");
    MetricsSink metrics(spec.metrics);
    if (spec.keep_signals) {
      std::string idx = std::to_string(run);
      idx.insert(0, static_cast<std::size_t>(std::max(0, width - static_cast<int>(idx.size()))), '0');
      RunDescription desc;
      desc.diagram_name = d.spec.name;
      desc.diagram_file = opt.diagram;
      desc.diagram_text = d.spec.text;
      desc.settings = d.spec.simulation;
      desc.flat_diagram_text = flattened_diagram_json(d.spec, d.spec.simulation).dump(2) + "\n";
      desc.sources = d.spec.sources;
      desc.formats = spec.formats.empty() ? std::vector<std::string>{"csv"} : spec.formats;
      ResultsFolder folder(opt.out / "runs" / idx, desc);
      folder.add_sink(metrics);
      r = simulate(*d.diagram, d.spec.simulation, folder.sink(), opt.stop);
      folder.finish(r);
    } else {
      r = simulate(*d.diagram, d.spec.simulation, metrics, opt.stop);
    }
    if (!r.complete && opt.stop.stop_requested()) {  // interrupted: not a result
      interrupted = true;
      return "";
    }
    if (r.complete)
      metric_values = metrics.values();
    else
      failure = r.failure;
  } catch (const InputError& e) {
    failure = "bad input: " + first_problem(e);
  } catch (const Interrupted&) {  // stopped while loading: not a result
    interrupted = true;
    return "";
  } catch (const std::exception& e) {
    failure = std::string("error: ") + e.what();
  }
  std::string line = std::to_string(run);
  for (std::size_t k = 0; k < values.size(); ++k) line += "," + csv_field(spec.axis(k).value_text(values[k]));
  line += failure.empty() ? ",1," : ",0," + csv_field(failure);
  const bool ran = failure.rfind("bad input: ", 0) != 0 && failure.rfind("error: ", 0) != 0;
  line += "," + (ran ? number_text(r.t_reached) : std::string()) + "," + (ran ? std::to_string(r.stats.steps) : "") +
          "," + (ran ? std::to_string(r.rhs_evals) : "") + "," +
          (ran ? std::to_string(r.time_events + r.state_events) : "");
  for (std::size_t c = 0; c < metric_cols.size(); ++c)
    line += "," + (c < metric_values.size() ? number_text(metric_values[c]) : std::string());
  failed = !failure.empty();
  return line;
}

void SweepRun::finish() {
  SweepOutcome& out = out_;
  json& info = info_;
  out.complete = out.resumed + out.done == out.runs_selected;
  out.wall = seconds_since(t0_);
  write_summary_files(opt_.out, out.columns, summary_, timings_, info["spec"]);
  info["runs_selected"] = out.runs_selected;
  info["runs_done"] = static_cast<long>(summary_.rows.size());
  info["runs_failed"] = out.failed;
  info["resumed"] = out.resumed;
  info["complete"] = out.complete;
  info["wall_time_s"] = out.wall;
  write_file_atomically(opt_.out / "sweep.json", info.dump(2) + "\n");
}

}  // namespace

SweepOutcome run_sweep(const SweepSpec& spec, const BlockRegistry& registry, const SweepOptions& opt) {
  return SweepRun(spec, registry, opt).run();
}

SweepOutcome merge_sweeps(const std::vector<fs::path>& shards, const fs::path& dest) {
  if (shards.empty()) throw InputError("sweep-merge: give the shard folders");
  SweepOutcome out;
  json first;
  SummaryText merged;
  std::map<long, double> timings;
  std::set<long> seen_shards;
  json shard_list = json::array();
  std::error_code ec;
  const fs::path dest_abs = fs::weakly_canonical(dest, ec);
  for (const auto& dir : shards) {
    if (!ec && fs::weakly_canonical(dir, ec) == dest_abs)
      throw InputError("sweep-merge: --out " + dest.string() +
                       " is one of the shards given: the merge would overwrite "
                       "it; choose another --out");
    std::string text;
    if (!read_sweep_file(dir / "sweep.json", text))
      throw InputError(dir.string() + ": no sweep.json here (is it a folder written by blocksim sweep?)");
    json info = json::parse(text, nullptr, false);
    if (info.is_discarded() || !info.is_object() || !info.contains("shard") || !info.contains("spec_sha256"))
      throw InputError(dir.string() + "/sweep.json: not a sweep's record");
    if (info["shard"].is_null())
      throw InputError(dir.string() +
                       ": is a merged sweep (sweep-merge wrote it), not a shard: merge the shards it "
                       "was merged from instead");
    if (!info["shard"].is_object() || !info["shard"].value("index", json()).is_number_integer() ||
        !info["shard"].value("count", json()).is_number_integer())
      throw InputError(dir.string() + "/sweep.json: its \"shard\" is not {\"index\": k, \"count\": n}");
    if (first.is_null()) {
      first = info;
      out.runs_total = info.value("runs_total", 0L);
      out.columns = info["columns"].get<std::vector<std::string>>();
    } else if (info["spec_sha256"] != first["spec_sha256"] || info["set"] != first["set"] ||
               info["shard"]["count"] != first["shard"]["count"] || info["diagram"] != first["diagram"]) {
      throw InputError(dir.string() + ": is a shard of another sweep than " + shards.front().string() +
                       " (its spec, --set, diagram or number of shards differ)");
    } else if (info.value("sources", json()) != first.value("sources", json())) {
      // Every file a run read (subsystems, plugins, URDFs, data files), not only the top
      // diagram: an edit between two shards makes their runs incomparable.
      throw InputError(dir.string() + ": its runs read other files than those of " + shards.front().string() + " (" +
                       changed_source(first.value("sources", json::array()), info.value("sources", json::array())) +
                       ")");
    }
    const long k = info["shard"]["index"].get<long>();
    if (!seen_shards.insert(k).second)
      throw InputError(dir.string() + ": shard " + std::to_string(k) + " is given twice");
    if (!info.value("complete", false))
      throw InputError(dir.string() + ": shard " + std::to_string(k) + " is incomplete (run it again with --resume)");
    SummaryText s = read_summary(dir / "summary.csv");
    if (merged.header.empty())
      merged.header = s.header;
    else if (s.header != merged.header)
      throw InputError(dir.string() + "/summary.csv: its columns differ from the other shards'");
    for (auto& [run, line] : s.rows) {
      if (!merged.rows.emplace(run, std::move(line)).second)
        throw InputError(dir.string() + ": run " + std::to_string(run) + " is in two shards");
    }
    for (const auto& [run, w] : read_timings(dir / "timings.csv")) timings[run] = w;
    out.wall += info.value("wall_time_s", 0.0);
    shard_list.push_back({{"folder", fs::absolute(dir).lexically_normal().string()}, {"index", k}});
  }
  const long count = first["shard"]["count"].get<long>();
  if (static_cast<long>(seen_shards.size()) != count) {
    std::string missing;
    for (long k = 0; k < count; ++k)
      if (!seen_shards.count(k)) missing += (missing.empty() ? "" : ", ") + std::to_string(k);
    throw InputError("sweep-merge: the sweep has " + std::to_string(count) + " shards; missing: " + missing);
  }
  if (static_cast<long>(merged.rows.size()) != out.runs_total)
    throw InputError("sweep-merge: the shards hold " + std::to_string(merged.rows.size()) + " rows of " +
                     std::to_string(out.runs_total) + " runs");
  fs::create_directories(dest, ec);
  FolderLock lock(dest);
  for (const auto& [run, line] : merged.rows) {
    const auto f = csv_split(line);
    const std::size_t success = std::find(out.columns.begin(), out.columns.end(), "success") - out.columns.begin();
    if (success < f.size() && f[success] == "0") ++out.failed;
  }
  out.done = out.runs_selected = out.runs_total;
  out.complete = true;
  write_summary_files(dest, out.columns, merged, timings, first["spec"]);
  json info = first;
  info["shard"] = nullptr;
  info["merged_from"] = shard_list;
  info["runs_selected"] = out.runs_total;
  info["runs_done"] = out.runs_total;
  info["runs_failed"] = out.failed;
  info["resumed"] = 0;
  info["complete"] = true;
  info["wall_time_s"] = out.wall;  // the shards' total
  write_file_atomically(dest / "sweep.json", info.dump(2) + "\n");
  return out;
}

}  // namespace blocksim
