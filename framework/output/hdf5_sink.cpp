#include "framework/output/hdf5_sink.hpp"

#include <hdf5.h>

#include <chrono>
#include <string>
#include <vector>

#include "framework/output/safe_files.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {

namespace {

using Clock = std::chrono::steady_clock;

// HDF5 prints its error stack to stderr unless told not to (per thread).
void quiet() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

struct Dataset {
  hid_t id = -1;
  hsize_t rows = 0;
  hsize_t width = 1;  // 1 and rank 1 for time vectors
  int rank = 1;
  hid_t mem_type = -1;
};

}  // namespace

struct Hdf5Sink::Impl {
  std::filesystem::path path;
  RunDescription desc;
  int gzip_level = 0;  // 0: no compression
  hid_t file = -1;
  LogLayout layout;
  std::vector<Dataset> times;  // one per layout.times
  Dataset event;
  std::vector<Dataset> signals;  // one per layout.signals
  std::vector<double> gather;
  std::vector<std::uint8_t> gather_u8;
  Clock::time_point last_flush;

  void check(herr_t status, const std::string& what) const {
    if (status < 0) throw OutputError("HDF5: cannot " + what + " in " + path.string());
  }
  hid_t check_id(hid_t id, const std::string& what) const {
    if (id < 0) throw OutputError("HDF5: cannot " + what + " in " + path.string());
    return id;
  }

  Dataset make(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type, int rank, hsize_t width) {
    Dataset d;
    d.rank = rank;
    d.width = width;
    d.mem_type = mem_type;
    const hsize_t dims[2] = {0, width}, maxdims[2] = {H5S_UNLIMITED, width};
    const hsize_t elem = H5Tget_size(file_type);
    // 16 KiB chunks (HDF5's guidance: 10 KiB to 1 MiB), of which the cache below holds one
    // per dataset: a chunk is written when the next one starts, on the writer thread while
    // the run goes on, and what is left for the close, after the run's last step, is one
    // partial chunk per dataset. (With 64 KiB chunks and a cache of four, a 5 000-row run
    // wrote all of its 1.5 MB at the close.)
    const hsize_t chunk_bytes = 16384;
    hsize_t chunk_rows = chunk_bytes / (elem * width);
    if (chunk_rows < 256) chunk_rows = 256;
    const hsize_t chunk[2] = {chunk_rows, width};
    const hid_t space = check_id(H5Screate_simple(rank, dims, maxdims), "make a dataspace");
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    herr_t st = H5Pset_chunk(dcpl, rank, chunk);
    if (gzip_level > 0 && st >= 0) st = H5Pset_shuffle(dcpl);
    if (gzip_level > 0 && st >= 0) st = H5Pset_deflate(dcpl, static_cast<unsigned>(gzip_level));
    if (st >= 0) st = H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER);
    const hid_t dapl = H5Pcreate(H5P_DATASET_ACCESS);
    // A cache of one chunk: a full chunk is written (and compressed) as soon as rows go to
    // the next, on the writer thread and in bounded memory.
    H5Pset_chunk_cache(dapl, 11, chunk_rows * width * elem, 1.0);
    if (st >= 0) d.id = H5Dcreate2(loc, name.c_str(), file_type, space, lcpl, dcpl, dapl);
    H5Pclose(dapl);
    H5Pclose(lcpl);
    H5Pclose(dcpl);
    H5Sclose(space);
    check_id(st < 0 ? -1 : d.id, "create dataset " + name);
    return d;
  }

  void append(Dataset& d, const void* data, hsize_t n) {
    if (n == 0) return;
    const hsize_t new_dims[2] = {d.rows + n, d.width};
    check(H5Dset_extent(d.id, new_dims), "extend a dataset");
    const hid_t fs = check_id(H5Dget_space(d.id), "get a dataspace");
    const hsize_t start[2] = {d.rows, 0}, count[2] = {n, d.width};
    herr_t st = H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, nullptr, count, nullptr);
    const hid_t ms = H5Screate_simple(d.rank, count, nullptr);
    if (st >= 0 && ms >= 0) st = H5Dwrite(d.id, d.mem_type, ms, fs, H5P_DEFAULT, data);
    if (ms >= 0) H5Sclose(ms);
    H5Sclose(fs);
    check(ms < 0 ? -1 : st, "write rows");
    d.rows += n;
  }

  // An attribute that exists (written at begin, rewritten at finish) is written over in
  // place: deleting and creating it again costs a rewrite of the object header.
  hid_t open_or_create(hid_t obj, const char* name, hid_t type, hid_t space) {
    return H5Aexists(obj, name) > 0 ? H5Aopen(obj, name, H5P_DEFAULT)
                                    : H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  }

  void set_string(hid_t obj, const char* name, const std::string& value) {
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t a = open_or_create(obj, name, type, space);
    const char* p = value.c_str();
    const herr_t st = a < 0 ? -1 : H5Awrite(a, type, &p);
    if (a >= 0) H5Aclose(a);
    H5Sclose(space);
    H5Tclose(type);
    check(st, std::string("write attribute ") + name);
  }

  void set_long(hid_t obj, const char* name, long value) {
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t a = open_or_create(obj, name, H5T_STD_I64LE, space);
    const long long v = value;
    const herr_t st = a < 0 ? -1 : H5Awrite(a, H5T_NATIVE_LLONG, &v);
    if (a >= 0) H5Aclose(a);
    H5Sclose(space);
    check(st, std::string("write attribute ") + name);
  }

  void flush() {
    check(H5Fflush(file, H5F_SCOPE_GLOBAL), "flush the file");
    last_flush = Clock::now();
  }

  void close_all() {
    for (auto& d : times)
      if (d.id >= 0) H5Dclose(d.id), d.id = -1;
    for (auto& d : signals)
      if (d.id >= 0) H5Dclose(d.id), d.id = -1;
    if (event.id >= 0) H5Dclose(event.id), event.id = -1;
    if (file >= 0) H5Fclose(file), file = -1;
  }
};

namespace {
// HDF5's own exit handler closes the files still open, and a file whose close failed (a
// write error at close: a full disk, a file-size limit) makes it crash there (in
// H5F__close_cb, HDF5 1.10.8) after the run has ended and said why. The exit has nothing
// left to save (the sinks close their files, and a failed file is reported), so the handler
// is not installed: asked for when libblocksim is loaded, before any HDF5 call (a process
// that used HDF5 already keeps its handler: the call then does nothing).
[[maybe_unused]] const bool kNoHdf5ExitHandler = (H5dont_atexit(), true);
}  // namespace

Hdf5Sink::Hdf5Sink(std::filesystem::path path, const RunDescription& description) : p_(std::make_unique<Impl>()) {
  quiet();
  p_->path = std::move(path);
  p_->desc = description;
  p_->gzip_level = description.hdf5_gzip_level;
}

Hdf5Sink::~Hdf5Sink() {
  quiet();
  p_->close_all();
}

void Hdf5Sink::begin(const LogLayout& layout) {
  quiet();
  Impl& p = *p_;
  p.layout = layout;
  // Created here rather than in the constructor: on the writer thread, beside the solver.
  // Exclusively: a file or link already at the name is an error, never written through
  // (the results folder removes the previous run's file first). A new file rather than a
  // truncated one also spares ext4 writing the old pages back at close.
  if (something_at(p.path))
    throw OutputError("cannot create " + p.path.string() +
                      ": something is already at that name (blocksim never writes through an existing file or link)");
  p.file = H5Fcreate(p.path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT);
  p.check_id(p.file, "create the file");
  p.set_string(p.file, "blocksim_version", BLOCKSIM_VERSION);
  p.set_string(p.file, "diagram", p.desc.diagram_name);
  p.set_string(p.file, "diagram_file", p.desc.diagram_file);
  p.set_string(p.file, "diagram_json", p.desc.diagram_text);
  nlohmann::json settings = stats_json(nullptr, p.desc);
  p.set_string(p.file, "settings", settings.dump());
  // What finish() writes, made now (a killed run's file says it is incomplete).
  p.set_string(p.file, "stats", settings.dump());
  p.set_long(p.file, "rows", 0);
  p.set_long(p.file, "complete", 0);
  p.set_string(p.file, "reason", "running (or the process was killed: rows up to the last flush are here)");
  for (const auto& t : layout.times) p.times.push_back(p.make(p.file, t.name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, 1));
  p.event = p.make(p.file, "event", H5T_STD_U8LE, H5T_NATIVE_UINT8, 1, 1);
  for (const auto& s : layout.signals) {
    p.signals.push_back(
        p.make(p.file, "signals/" + s.name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 2, static_cast<hsize_t>(s.width)));
    const hid_t ds = p.signals.back().id;
    p.set_string(ds, "time", "/" + layout.times[static_cast<std::size_t>(s.time)].name);
    p.set_long(ds, "every", s.every);
    std::string cols;
    for (int c = 0; c < s.width; ++c) cols += (c ? "," : "") + layout.columns[static_cast<std::size_t>(s.first + c)];
    p.set_string(ds, "columns", cols);
  }
  p.flush();
}

void Hdf5Sink::write(const RowBlock& rows) {
  quiet();
  Impl& p = *p_;
  const std::size_t n = rows.size();
  // Gathered through a pointer into a buffer that only grows: no per-row call, and no
  // zeroing of what is written over anyway.
  const auto buffer = [&p](std::size_t values) {
    if (p.gather.size() < values) p.gather.resize(values);
    return p.gather.data();
  };
  // Time vectors: rows where their signals are due (the first: every row).
  p.append(p.times[0], rows.times(), n);
  for (std::size_t ti = 1; ti < p.layout.times.size(); ++ti) {
    const int every = p.layout.times[ti].every;
    double* to = buffer(n);
    std::size_t k = 0;
    for (std::size_t i = 0; i < n; ++i)
      if (LogLayout::due(every, rows.grid(i))) to[k++] = rows.t(i);
    p.append(p.times[ti], to, k);
  }
  if (p.gather_u8.size() < n) p.gather_u8.resize(n);
  for (std::size_t i = 0; i < n; ++i) p.gather_u8[i] = static_cast<std::uint8_t>(rows.kind(i));
  p.append(p.event, p.gather_u8.data(), n);
  for (std::size_t si = 0; si < p.layout.signals.size(); ++si) {
    const auto& s = p.layout.signals[si];
    const std::size_t w = static_cast<std::size_t>(s.width);
    double* const to = buffer(n * w);
    std::size_t k = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!LogLayout::due(s.every, rows.grid(i))) continue;
      const double* v = rows.row(i) + s.first;
      double* o = to + k * w;
      for (std::size_t c = 0; c < w; ++c) o[c] = v[c];
      ++k;
    }
    p.append(p.signals[si], to, k);
  }
  if (Clock::now() - p.last_flush > std::chrono::seconds(1)) p.flush();
}

void Hdf5Sink::finish(const SimulationResult& r) {
  quiet();
  Impl& p = *p_;
  if (p.file < 0) return;
  try {
    nlohmann::json stats = stats_json(&r, p.desc);
    p.set_string(p.file, "stats", stats.dump());
    p.set_string(p.file, "reason", r.complete ? "" : r.failure);
    p.set_long(p.file, "rows", static_cast<long>(p.times.empty() ? 0 : p.times[0].rows));
    p.set_long(p.file, "complete", r.complete ? 1 : 0);
    // The final state as final_state.json has it, where an attribute can hold it (HDF5's
    // attributes stay under 64 KiB; a larger state is in final_state.json only).
    if (!r.final_state.is_null()) {
      const std::string state = r.final_state.dump();
      if (state.size() < 60000) p.set_string(p.file, "final_state", state);
    }
  } catch (...) {
    p.close_all();
    throw;
  }
  p.close_all();
}

}  // namespace blocksim
