// Numbers from a CSV file a diagram names (a lookup table, a measured signal): rows of
// comma-separated cells, the first row optionally a header of column names. Blank lines and
// lines starting with '#' are skipped; a cell may be quoted ("name, with comma").
// Every problem names the file, the line and the column (1-based).
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace blocksim {

class CsvTable {
 public:
  // Reads `path` (a regular file of bounded size, read_text_file's rules). With `header`,
  // the first row gives the column names. Every row must have as many cells as the first.
  // Throws std::runtime_error ("motor.csv:3: ...").
  static CsvTable read(const std::string& path, bool header);

  const std::string& path() const { return path_; }
  const std::vector<std::string>& names() const { return names_; }
  std::size_t rows() const { return cells_.size(); }
  std::size_t cols() const { return cols_; }
  const std::string& cell(std::size_t row, std::size_t col) const { return cells_[row][col]; }
  // The cell as a finite number, or a runtime_error at its line and column.
  double number(std::size_t row, std::size_t col) const;
  // The named column's numbers (every row); a runtime_error naming the column and the
  // names there are when there is no such column.
  std::vector<double> column(const std::string& name) const;
  // Where a cell is, for messages: "motor.csv:4:2".
  std::string where(std::size_t row, std::size_t col) const;

 private:
  std::string path_;
  std::vector<std::string> names_;
  std::vector<std::vector<std::string>> cells_;  // the data rows
  std::vector<int> lines_;                       // each data row's line in the file
  std::size_t cols_ = 0;
};

}  // namespace blocksim
