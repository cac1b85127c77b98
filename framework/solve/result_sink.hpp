// Result sinks: where a run's rows go while it runs.
//
// The simulator evaluates the logged signals on the output grid (and at events) and hands
// them to a ResultSink in blocks of rows of a fixed capacity, so what a run holds in memory
// does not grow with its length. Sinks: in memory (MemorySink, for compare, stiffness and
// tests), CSV, HDF5 and MAT files (csv_sink.hpp, hdf5_sink.hpp, mat_sink.hpp), progress on
// a terminal (progress_sink.hpp); SinkList sends the rows to several; WriterThread
// (writer_thread.hpp) evaluates and writes them on a thread of its own.
//
// Row kinds. Every output time gives one row. At an event (a time breakpoint or a located
// zero crossing) the signals jump, and two rows share the event time: the left limit just
// before it (RowKind::before_event) and the value just after (RowKind::after_event).
//
// Decimation. Each logged signal has an `every` k: it is sampled on every k-th point of the
// output grid (grid index % k == 0), at t_start, at t_final and at every event row. A row
// is written when at least one signal is due; a signal that is not due in a row has no
// value there (an empty CSV cell, NaN in memory, no element in its HDF5/MAT array).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace blocksim {

class CompiledDiagram;
struct SimulationResult;
class WriterThread;

enum class RowKind : std::uint8_t { sample = 0, before_event = 1, after_event = 2 };

// Writing results failed (disk full, permission, a folder that vanished).
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The columns of a run's rows and which rows each logged signal is sampled in.
struct LogLayout {
  struct Signal {
    std::string name;  // "block.port" (hierarchical: "controller/law.u")
    int first = 0;     // first column
    int width = 0;
    int every = 1;
    int time = 0;  // index into `times`
  };
  // A time vector: the times of the rows a set of signals is sampled in. times[0], "t",
  // is every row written; "t_every_K" is the rows of signals with every = K when that is
  // fewer rows.
  struct Times {
    std::string name;
    int every = 1;
  };
  std::vector<std::string> columns;  // "block.port[i]", the width of a row
  std::vector<Signal> signals;
  std::vector<Times> times;

  static LogLayout of(const CompiledDiagram& diagram);
  int width() const { return static_cast<int>(columns.size()); }
  // grid: the output-grid index of a sample row; -1 for event rows and the final row.
  // (every == 1 first: a 64-bit division per row and signal cost a writer more than
  // gathering the row.)
  static bool due(int every, long grid) { return every == 1 || grid < 0 || grid % every == 0; }
  bool any_due(long grid) const;
};

// A block of rows, row-major, with a fixed capacity (appending never allocates).
class RowBlock {
 public:
  RowBlock() = default;
  RowBlock(int width, std::size_t capacity);
  // Appends a row and returns where its `width` values go.
  double* append(double t, long grid, RowKind kind);
  std::size_t size() const { return t_.size(); }
  std::size_t capacity() const { return capacity_; }
  bool empty() const { return t_.empty(); }
  bool full() const { return t_.size() >= capacity_; }
  void clear();
  int width() const { return width_; }
  double t(std::size_t i) const { return t_[i]; }
  const double* times() const { return t_.data(); }  // size() values
  long grid(std::size_t i) const { return grid_[i]; }
  RowKind kind(std::size_t i) const { return kind_[i]; }
  const double* row(std::size_t i) const { return values_.data() + i * static_cast<std::size_t>(width_); }
  void copy_from(const RowBlock& other);  // same width and capacity; no allocation

 private:
  int width_ = 0;
  std::size_t capacity_ = 0;
  std::vector<double> t_, values_;
  std::vector<long> grid_;
  std::vector<RowKind> kind_;
};

// Progress of a run, for sinks that report it.
struct RunProgress {
  double t = 0, t_start = 0, t_final = 0;
  long steps = 0, events = 0;
  double wall = 0;  // seconds since the run started
};

class ResultSink {
 public:
  virtual ~ResultSink() = default;
  // Before the first row.
  virtual void begin(const LogLayout& layout) { (void)layout; }
  // Rows in time order. Throws OutputError when they cannot be written.
  virtual void write(const RowBlock& rows) = 0;
  // Now and then (a few times a second at most) while the run goes on.
  virtual void progress(const RunProgress& p) { (void)p; }
  // Once, after the last row: the run's outcome and statistics (without the rows).
  virtual void finish(const SimulationResult& result) { (void)result; }
  // A sink that evaluates the logged signals itself, from states (writer_thread.hpp).
  virtual WriterThread* as_writer_thread() { return nullptr; }
};

// Keeps the rows in a SimulationResult's arrays (NaN where a signal is not due).
class MemorySink final : public ResultSink {
 public:
  explicit MemorySink(SimulationResult& r) : r_(r) {}
  void begin(const LogLayout& layout) override;
  void write(const RowBlock& rows) override;

 private:
  SimulationResult& r_;
  LogLayout layout_;
  bool decimated_ = false;
};

// Sends everything to several sinks, in order.
class SinkList final : public ResultSink {
 public:
  void add(ResultSink& s) { sinks_.push_back(&s); }
  bool empty() const { return sinks_.empty(); }
  void begin(const LogLayout& layout) override;
  void write(const RowBlock& rows) override;
  void progress(const RunProgress& p) override;
  void finish(const SimulationResult& r) override;

 private:
  std::vector<ResultSink*> sinks_;
};

}  // namespace blocksim
