#include "framework/solve/result_sink.hpp"

#include <exception>
#include <map>
#include <numeric>
#include <limits>

#include "framework/solve/compiled_diagram.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {

LogLayout LogLayout::of(const CompiledDiagram& diagram) {
  LogLayout l;
  l.columns = diagram.logged_columns();
  int col = 0;
  for (const auto& s : diagram.logged()) {
    l.signals.push_back({s.name, col, s.size, std::max(1, s.every), 0});
    col += s.size;
  }
  // A signal uses "t" when its rows are every row written: when its `every` divides every
  // other signal's (rows with grid % k == 0 include those of any multiple of k), that is,
  // divides their greatest common divisor. Linear in the signals: a log list may have 1e5.
  l.times.push_back({"t", 1});
  int all = 0;
  for (const auto& s : l.signals) all = std::gcd(all, s.every);
  std::map<int, int> time_of;  // every -> its time column, for the others
  for (auto& s : l.signals) {
    if (all % s.every == 0) {
      l.times[0].every = s.every;
      continue;
    }
    const auto [it, fresh] = time_of.emplace(s.every, static_cast<int>(l.times.size()));
    if (fresh) l.times.push_back({"t_every_" + std::to_string(s.every), s.every});
    s.time = it->second;
  }
  return l;
}

bool LogLayout::any_due(long grid) const {
  if (grid < 0 || signals.empty()) return true;
  for (const auto& s : signals)
    if (due(s.every, grid)) return true;
  return false;
}

RowBlock::RowBlock(int width, std::size_t capacity) : width_(width), capacity_(capacity) {
  t_.reserve(capacity);
  grid_.reserve(capacity);
  kind_.reserve(capacity);
  values_.reserve(capacity * static_cast<std::size_t>(width));
}

double* RowBlock::append(double t, long grid, RowKind kind) {
  t_.push_back(t);
  grid_.push_back(grid);
  kind_.push_back(kind);
  values_.resize(values_.size() + static_cast<std::size_t>(width_));
  return values_.data() + values_.size() - static_cast<std::size_t>(width_);
}

void RowBlock::clear() {
  t_.clear();
  grid_.clear();
  kind_.clear();
  values_.clear();
}

void RowBlock::copy_from(const RowBlock& o) {
  t_.assign(o.t_.begin(), o.t_.end());
  grid_.assign(o.grid_.begin(), o.grid_.end());
  kind_.assign(o.kind_.begin(), o.kind_.end());
  values_.assign(o.values_.begin(), o.values_.end());
}

// --- MemorySink ------------------------------------------------------------------

void MemorySink::begin(const LogLayout& layout) {
  layout_ = layout;
  decimated_ = false;
  for (const auto& sg : layout.signals) decimated_ = decimated_ || sg.every > 1;
  r_.columns = layout.columns;
}

void MemorySink::write(const RowBlock& rows) {
  const auto w = static_cast<std::size_t>(rows.width());
  const std::size_t n = rows.size(), first = r_.times.size();
  if (n == 0) return;
  r_.times.resize(first + n);
  r_.kinds.resize(first + n);
  for (std::size_t i = 0; i < n; ++i) r_.times[first + i] = rows.t(i), r_.kinds[first + i] = rows.kind(i);
  r_.values.insert(r_.values.end(), rows.row(0), rows.row(0) + n * w);
  if (!decimated_) return;
  for (std::size_t i = 0; i < n; ++i)
    for (const auto& s : layout_.signals)
      if (!LogLayout::due(s.every, rows.grid(i)))
        for (int c = 0; c < s.width; ++c)
          r_.values[(first + i) * w + static_cast<std::size_t>(s.first + c)] = std::numeric_limits<double>::quiet_NaN();
}

// --- SinkList --------------------------------------------------------------------

void SinkList::begin(const LogLayout& layout) {
  for (auto* s : sinks_) s->begin(layout);
}
namespace {
// Calls f on every sink even if one throws, then rethrows the first exception: a failing
// sink (a full disk) must not keep the others from their rows or from closing their files.
template <class F>
void each_sink(const std::vector<ResultSink*>& sinks, F&& f) {
  std::exception_ptr first;
  for (auto* s : sinks) {
    try {
      f(*s);
    } catch (...) {
      if (!first) first = std::current_exception();
    }
  }
  if (first) std::rethrow_exception(first);
}
}  // namespace

void SinkList::write(const RowBlock& rows) {
  // The others keep every row the failing one was given, and its error ends the run.
  each_sink(sinks_, [&](ResultSink& s) { s.write(rows); });
}
void SinkList::progress(const RunProgress& p) {
  for (auto* s : sinks_) s->progress(p);
}
void SinkList::finish(const SimulationResult& r) {
  // Every sink gets to finish (close its file, say "incomplete") even if one fails.
  each_sink(sinks_, [&](ResultSink& s) { s.finish(r); });
}

}  // namespace blocksim
