#include "framework/output/results_folder.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include <hdf5.h>

#include "framework/output/csv_sink.hpp"
#include "framework/output/hdf5_sink.hpp"
#include "framework/output/mat_sink.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {

namespace fs = std::filesystem;

int parse_compression(const std::string& text) {
  if (text == "none") return 0;
  if (text == "gzip") return 1;
  if (text.size() == 6 && text.compare(0, 5, "gzip:") == 0 && text[5] >= '1' && text[5] <= '9') return text[5] - '0';
  return -1;
}

std::string results_file_name(const std::string& format) {
  if (format == "csv") return "signals.csv";
  if (format == "hdf5") return "signals.h5";
  if (format == "mat") return "signals.mat";
  return "";
}

namespace {
double peak_memory_mib();
}

nlohmann::json stats_json(const SimulationResult* r, const RunDescription& d) {
  const SimulationSettings& s = d.settings;
  nlohmann::json j;
  j["blocksim_version"] = BLOCKSIM_VERSION;
  j["diagram"] = d.diagram_name;
  j["solver"] = s.solver.to_json();
  j["t_start"] = s.t_start;
  j["t_final"] = s.t_final;
  j["output_interval"] = s.effective_output_interval();
  nlohmann::json files = nlohmann::json::array();
  for (const auto& f : d.formats) files.push_back(results_file_name(f));
  j["files"] = files;
  j["sources"] = d.sources;
  if (!r) {
    j["complete"] = false;
    j["success"] = false;
    j["running"] = true;
    j["reason"] =
        "the run has not finished (if no blocksim process is running, it was killed: "
        "signals.csv and signals.h5 hold the rows written until then)";
    return j;
  }
  j["complete"] = r->complete;
  j["success"] = r->complete;
  j["reason"] = r->complete ? "" : r->failure;
  j["t_reached"] = r->t_reached;
  j["rows"] = r->rows();
  j["stats"] = r->stats.to_json();
  j["engine_rhs_evals"] = r->rhs_evals;
  nlohmann::json by_block = nlohmann::json::object();
  for (const auto& e : r->events) {
    if (e.count == 0) continue;
    auto& b = by_block[e.block];
    b["total"] = (b.contains("total") ? b["total"].get<long>() : 0L) + e.count;
    b["by_zero_crossing"][e.kind] = e.count;
  }
  j["events"] = {{"total", r->time_events + r->state_events},
                 {"time_events", r->time_events},
                 {"sample_hits", r->sample_hits},
                 {"state_events", r->state_events},
                 {"by_block", by_block}};
  j["wall_time_s"] = r->wall_time;
  j["peak_memory_mib"] = peak_memory_mib();  // of the whole process, so far
  return j;
}

namespace {
// The process's peak resident memory (VmHWM of /proc/self/status, Linux) in MiB; -1 when
// unknown. Unlike getrusage's ru_maxrss it is not inherited across exec from the parent.
// Read with one read() into a buffer on the stack: an ifstream and getline over it cost a
// sixth of the HDF5 sink's finish, which runs after the last step.
double peak_memory_mib() {
  const int fd = ::open("/proc/self/status", O_RDONLY | O_CLOEXEC);
  if (fd < 0) return -1;
  char buf[8192];
  std::size_t n = 0;
  for (ssize_t got; n + 1 < sizeof buf && (got = ::read(fd, buf + n, sizeof buf - 1 - n)) > 0;)
    n += static_cast<std::size_t>(got);
  ::close(fd);
  buf[n] = '\0';
  const char* line = std::strstr(buf, "\nVmHWM:");
  return line ? std::strtod(line + 7, nullptr) / 1024.0 : -1;
}

const char* const kManifest = ".blocksim-manifest";

// A name the manifest may list: a plain file name in the folder, nothing else.
bool plain_name(const std::string& n) {
  return !n.empty() && n != "." && n != ".." && n.find('/') == std::string::npos && n[0] != '.';
}
}  // namespace

ResultsFolder::ResultsFolder(fs::path dir, RunDescription description)
    : dir_(std::move(dir)), desc_(std::move(description)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw OutputError("cannot create " + dir_.string() + ": " + ec.message());
  if (!fs::is_directory(dir_, ec))
    throw OutputError("cannot write results into " + dir_.string() + ": it is not a folder");
  if (something_at(dir_ / "sweep.json"))
    throw OutputError(dir_.string() +
                      " is a sweep's folder (it holds sweep.json): a run's results would mix with "
                      "the sweep's; choose another --out");
  lock_ = std::make_unique<FolderLock>(dir_);
  // What the previous run wrote goes, so the folder is this run's alone: the files its
  // manifest lists, nothing else.
  std::string manifest;
  if (read_regular_file(dir_ / kManifest, manifest)) {
    std::istringstream in(manifest);
    for (std::string line; std::getline(in, line);)
      if (plain_name(line) && ::unlink((dir_ / line).c_str()) != 0 && errno != ENOENT)
        throw OutputError("cannot remove " + (dir_ / line).string() +
                          " (written by an earlier run): " + std::strerror(errno));
  }
  // Whatever is still at a name a run writes was not written by blocksim: refuse, rather
  // than delete or overwrite a user's file.
  for (const char* name : {"signals.csv", "signals.h5", "signals.mat", "stats.json", "diagram.json",
                           "diagram.flat.json", "final_state.json"})
    if (something_at(dir_ / name))
      throw OutputError(dir_.string() + " holds " + name + ", which no blocksim manifest (" + kManifest +
                        ") lists: blocksim removes only the files it wrote; move it away or choose another --out");

  files_ = {"diagram.json", "stats.json", "final_state.json"};
  if (!desc_.flat_diagram_text.empty()) files_.push_back("diagram.flat.json");
  for (const auto& f : desc_.formats) files_.push_back(results_file_name(f));
  write_manifest();
  write_file_atomically(dir_ / "diagram.json", desc_.diagram_text);
  if (!desc_.flat_diagram_text.empty()) write_file_atomically(dir_ / "diagram.flat.json", desc_.flat_diagram_text);
  write_file_atomically(dir_ / "stats.json", stats_json(nullptr, desc_).dump(2) + "\n");
  for (const auto& f : desc_.formats) {
    const fs::path p = dir_ / results_file_name(f);
    if (f == "csv")
      file_sinks_.push_back(std::make_unique<CsvSink>(p));
    else if (f == "hdf5")
      file_sinks_.push_back(std::make_unique<Hdf5Sink>(p, desc_));
    else if (f == "mat")
      file_sinks_.push_back(std::make_unique<MatSink>(p, desc_));
    else
      throw OutputError("unknown results format \"" + f + "\"");
  }
  for (auto& s : file_sinks_) list_.add(*s);
}

ResultsFolder::~ResultsFolder() {
  writer_.reset();
  file_sinks_.clear();
  lock_.reset();  // releases the lock
}

ResultSink& ResultsFolder::sink(ResultSink* progress) {
  if (!writer_) writer_ = std::make_unique<WriterThread>(list_, progress);
  return *writer_;
}

void ResultsFolder::add_file(const std::string& name) {
  if (!plain_name(name)) return;
  for (const auto& f : files_)
    if (f == name) return;
  files_.push_back(name);
  write_manifest();
}

void ResultsFolder::write_manifest() {
  std::string text;
  for (const auto& f : files_) text += f + "\n";
  write_file_atomically(dir_ / kManifest, text);
}

namespace {
// Whether a results file holds what a reader can open: HDF5 that opens, a MAT-file whose
// elements (8-byte tag: type, size) end exactly at its end; CSV is cut back to whole rows
// by its sink.
bool readable(const std::string& format, const fs::path& p) {
  if (format == "hdf5") {
    const hid_t f = H5Fopen(p.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    return f >= 0 && H5Fclose(f) >= 0;
  }
  if (format != "mat") return true;
  // The tags only, read where they are (the file may hold gigabytes of rows).
  const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return false;
  struct stat st {};
  const bool regular = ::fstat(fd, &st) == 0 && S_ISREG(st.st_mode);
  const auto size = regular ? static_cast<std::uint64_t>(st.st_size) : 0;
  std::uint64_t at = 128;  // the header
  bool ok = regular && size >= at;
  while (ok && at + 8 <= size) {
    std::uint32_t tag[2];
    ok = ::pread(fd, tag, 8, static_cast<off_t>(at)) == 8;
    // A small element has its data inside the tag; another, its size after the type.
    at += tag[0] >> 16 != 0 ? 8 : 8 + ((static_cast<std::uint64_t>(tag[1]) + 7) / 8) * 8;
  }
  ::close(fd);
  return ok && at == size;
}
}  // namespace

std::vector<std::string> ResultsFolder::finish(const SimulationResult& r) {
  // The state first: stats.json saying "complete" is the last thing a run writes.
  if (!r.final_state.is_null()) write_file_atomically(dir_ / "final_state.json", r.final_state.dump(1) + "\n");
  // It lists the results files there are: one a failed write never made (a MAT file is
  // written whole at the end), or left unreadable (then removed), is not among them.
  RunDescription d = desc_;
  std::string removed;
  std::erase_if(d.formats, [&](const std::string& f) {
    const fs::path p = dir_ / results_file_name(f);
    if (!something_at(p)) return true;
    if (readable(f, p)) return false;
    ::unlink(p.c_str());
    removed += (removed.empty() ? "" : ", ") + results_file_name(f);
    return true;
  });
  nlohmann::json j = stats_json(&r, d);
  if (!removed.empty())
    j["reason"] = j["reason"].get<std::string>() + "; " + removed + " could not be completed and was removed";
  write_file_atomically(dir_ / "stats.json", j.dump(2) + "\n");
  std::vector<std::string> kept;
  for (const auto& f : d.formats) kept.push_back(results_file_name(f));
  return kept;
}

}  // namespace blocksim
