// CSV results, written as the run goes: a header `t,event,<column>...`, then one line per
// row. Numbers are the shortest text that reads back to the same double; a signal that is
// not due in a row (decimation) has an empty cell. The event column is 0 for a sample, 1
// for the row just before an event (the left limit) and 2 for the row just after it.
//
// Each block of rows is formatted into one reused buffer and written with one write(2):
// after the process is killed the file holds every block written so far.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "framework/solve/result_sink.hpp"

namespace blocksim {

class CsvSink final : public ResultSink {
 public:
  explicit CsvSink(std::filesystem::path path);  // creates (truncates) the file; OutputError
  ~CsvSink() override;
  CsvSink(const CsvSink&) = delete;
  CsvSink& operator=(const CsvSink&) = delete;
  void begin(const LogLayout& layout) override;
  void write(const RowBlock& rows) override;
  void finish(const SimulationResult& r) override;

 private:
  void put(const char* data, std::size_t n);
  std::filesystem::path path_;
  int fd_ = -1;
  LogLayout layout_;
  std::vector<char> buf_;
  std::size_t bytes_ = 0, rows_ = 0;  // written whole: the header and every row so far
  double last_t_ = 0.0;               // of the last row written
};

// Formats rows as CSV lines (no header) at the start of `out` (grown when too small) and
// returns the length of the text. Exposed for benchmarks.
std::size_t format_csv_rows(const RowBlock& rows, const LogLayout& layout, std::vector<char>& out);

}  // namespace blocksim
