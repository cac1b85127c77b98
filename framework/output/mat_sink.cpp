#include "framework/output/mat_sink.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "framework/output/mat_file.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {

std::string mat_variable_name(const std::string& signal) {
  std::string n;
  for (char c : signal) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    n += ok ? c : '_';
  }
  if (n.empty() || !((n[0] >= 'a' && n[0] <= 'z') || (n[0] >= 'A' && n[0] <= 'Z'))) n = "s_" + n;
  if (n.size() > 63) n.resize(63);  // MATLAB's namelengthmax
  return n;
}

namespace {

// A column of numbers kept in an unnamed temporary file until the end.
struct Spool {
  std::FILE* f = nullptr;
  std::uint64_t count = 0;
  std::vector<double> pending;
};

}  // namespace

struct MatSink::Impl {
  std::filesystem::path path;
  RunDescription desc;
  LogLayout layout;
  std::vector<Spool> times;  // per layout.times
  Spool event;
  std::vector<std::vector<Spool>> signals;  // [signal][column]
  std::vector<std::string> names;           // MAT variable per signal
  bool failed = false;

  [[noreturn]] void fail(const std::string& what) const {
    throw OutputError(what + " " + path.string() + ": " + std::strerror(errno));
  }

  void open(Spool& s) {
    std::string tmpl = (path.parent_path() / ("." + path.filename().string() + ".spool-XXXXXX")).string();
    const int fd = ::mkstemp(tmpl.data());
    if (fd < 0) fail("cannot make a temporary file beside");
    ::unlink(tmpl.c_str());  // unnamed from now on: it goes away with the process
    s.f = ::fdopen(fd, "w+b");
    if (!s.f) {
      ::close(fd);
      fail("cannot open a temporary file beside");
    }
  }
  void push(Spool& s) {
    if (s.pending.empty()) return;
    if (std::fwrite(s.pending.data(), sizeof(double), s.pending.size(), s.f) != s.pending.size())
      fail("cannot write a temporary file for");
    s.count += s.pending.size();
    s.pending.clear();
  }
  void close_spools() {
    auto close = [](Spool& s) {
      if (s.f) std::fclose(s.f), s.f = nullptr;
    };
    for (auto& s : times) close(s);
    close(event);
    for (auto& cols : signals)
      for (auto& s : cols) close(s);
  }

  // Writes a double matrix of the spooled columns: matio takes a variable whole, so its
  // columns are read back into one column-major buffer, one variable at a time. The buffer
  // is sized once for the largest variable and reused: a fresh allocation per variable
  // leaves freed blocks in the heap that the process's peak memory then counts as well.
  std::vector<double> buffer;
  void double_variable(MatFile& out, const std::string& name, std::vector<Spool*> cols) {
    const std::uint64_t rows = cols.empty() ? 0 : cols[0]->count;
    if (buffer.size() < rows * cols.size()) buffer.resize(static_cast<std::size_t>(rows * cols.size()));
    double* at = buffer.data();
    for (Spool* s : cols) {
      if (std::fflush(s->f) != 0 || std::fseek(s->f, 0, SEEK_SET) != 0) fail("cannot read back a temporary file for");
      const auto n = static_cast<std::size_t>(s->count);
      if (std::fread(at, sizeof(double), n, s->f) != n) fail("cannot read back a temporary file for");
      at += n;
    }
    out.matrix(name, buffer.data(), rows, cols.size());
  }
};

MatSink::MatSink(std::filesystem::path path, const RunDescription& description) : p_(std::make_unique<Impl>()) {
  p_->path = std::move(path);
  p_->desc = description;
}

MatSink::~MatSink() { p_->close_spools(); }

void MatSink::begin(const LogLayout& layout) {
  Impl& p = *p_;
  p.layout = layout;
  std::set<std::string> used = {"t", "event", "blocksim_info"};
  for (const auto& t : layout.times) used.insert(t.name);
  for (const auto& s : layout.signals) {
    std::string n = mat_variable_name(s.name), base = n;
    for (int k = 2; used.count(n); ++k) {
      const std::string suffix = "_" + std::to_string(k);
      n = base.substr(0, 63 - suffix.size()) + suffix;
    }
    used.insert(n);
    p.names.push_back(n);
  }
  p.times.resize(layout.times.size());
  for (auto& s : p.times) p.open(s);
  p.open(p.event);
  p.signals.resize(layout.signals.size());
  for (std::size_t i = 0; i < layout.signals.size(); ++i) {
    p.signals[i].resize(static_cast<std::size_t>(layout.signals[i].width));
    for (auto& s : p.signals[i]) p.open(s);
  }
}

void MatSink::write(const RowBlock& rows) {
  Impl& p = *p_;
  const std::size_t n = rows.size();
  for (std::size_t ti = 0; ti < p.times.size(); ++ti) {
    const int every = ti == 0 ? 1 : p.layout.times[ti].every;
    for (std::size_t i = 0; i < n; ++i)
      if (ti == 0 || LogLayout::due(every, rows.grid(i))) p.times[ti].pending.push_back(rows.t(i));
    p.push(p.times[ti]);
  }
  for (std::size_t i = 0; i < n; ++i) p.event.pending.push_back(static_cast<double>(rows.kind(i)));
  p.push(p.event);
  for (std::size_t si = 0; si < p.signals.size(); ++si) {
    const auto& s = p.layout.signals[si];
    for (int c = 0; c < s.width; ++c) {
      Spool& sp = p.signals[si][static_cast<std::size_t>(c)];
      for (std::size_t i = 0; i < n; ++i)
        if (LogLayout::due(s.every, rows.grid(i))) sp.pending.push_back(rows.row(i)[s.first + c]);
      p.push(sp);
    }
  }
}

void MatSink::finish(const SimulationResult& r) {
  Impl& p = *p_;
  if (p.times.empty()) return;  // begin() never ran
  nlohmann::json info = stats_json(&r, p.desc);
  nlohmann::json vars = nlohmann::json::object();
  for (std::size_t i = 0; i < p.layout.signals.size(); ++i) {
    const auto& s = p.layout.signals[i];
    nlohmann::json cols = nlohmann::json::array();
    for (int c = 0; c < s.width; ++c) cols.push_back(p.layout.columns[static_cast<std::size_t>(s.first + c)]);
    vars[p.names[i]] = {{"signal", s.name},
                        {"time", p.layout.times[static_cast<std::size_t>(s.time)].name},
                        {"every", s.every},
                        {"columns", cols}};
  }
  info["variables"] = vars;
  info["event"] = "0: a sample; 1: the row just before an event (left limit); 2: the row just after it";

  std::uint64_t largest = p.times[0].count;
  for (const auto& cols : p.signals)
    if (!cols.empty()) largest = std::max<std::uint64_t>(largest, cols.size() * cols[0].count);
  try {
    p.buffer.reserve(static_cast<std::size_t>(largest));
    MatFile out(p.path);
    out.text("blocksim_info", info.dump(-1, ' ', /*ensure_ascii=*/true));
    p.double_variable(out, "t", {&p.times[0]});
    p.double_variable(out, "event", {&p.event});
    for (std::size_t ti = 1; ti < p.times.size(); ++ti) p.double_variable(out, p.layout.times[ti].name, {&p.times[ti]});
    for (std::size_t si = 0; si < p.signals.size(); ++si) {
      std::vector<Spool*> cols;
      for (auto& s : p.signals[si]) cols.push_back(&s);
      p.double_variable(out, p.names[si], cols);
    }
    out.commit();
    p.buffer = {};
  } catch (...) {
    p.close_spools();
    throw;
  }
  p.close_spools();
}

}  // namespace blocksim
