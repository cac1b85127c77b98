#include "framework/core/csv_table.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>

#include "framework/core/diagnostics.hpp"
#include "framework/core/text_file.hpp"

namespace blocksim {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

// One line's cells; false when a quote is not closed.
bool split_line(const std::string& line, std::vector<std::string>& out) {
  out.clear();
  std::string cell;
  bool quoted = false, was_quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        cell += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        cell += c;
      }
    } else if (c == '"' && trim(cell).empty()) {
      quoted = was_quoted = true;
      cell.clear();
    } else if (c == ',') {
      out.push_back(was_quoted ? cell : trim(cell));
      cell.clear();
      was_quoted = false;
    } else if (!(was_quoted && (c == ' ' || c == '\t' || c == '\r'))) {
      cell += c;
    }
  }
  out.push_back(was_quoted ? cell : trim(cell));
  return !quoted;
}

}  // namespace

CsvTable CsvTable::read(const std::string& path, bool header) {
  CsvTable t;
  t.path_ = path;
  std::string text;
  Diagnostics d;
  if (!read_text_file(path, text, d, "CSV")) throw std::runtime_error(path + ": " + d.items().front().message);
  std::size_t pos = 0;
  int line_no = 0;
  std::vector<std::string> cells;
  while (pos < text.size()) {
    auto end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    const std::string bare = trim(line);
    if (bare.empty() || bare[0] == '#') continue;
    if (!split_line(line, cells))
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": a quote is not closed");
    if (t.cols_ == 0) {
      t.cols_ = cells.size();
    } else if (cells.size() != t.cols_) {
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": " + std::to_string(cells.size()) +
                               " cells, the first row has " + std::to_string(t.cols_));
    }
    if (header && t.names_.empty()) {
      t.names_ = cells;
      continue;
    }
    t.cells_.push_back(cells);
    t.lines_.push_back(line_no);
  }
  if (t.cells_.empty()) throw std::runtime_error(path + ": no rows of numbers" + (header ? " after the header" : ""));
  return t;
}

std::string CsvTable::where(std::size_t row, std::size_t col) const {
  return path_ + ":" + std::to_string(lines_[row]) + ":" + std::to_string(col + 1);
}

double CsvTable::number(std::size_t row, std::size_t col) const {
  const std::string& s = cells_[row][col];
  errno = 0;
  char* end = nullptr;
  const double v = s.empty() ? 0.0 : std::strtod(s.c_str(), &end);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v))
    throw std::runtime_error(where(row, col) + ": \"" + safe_snippet(s) + "\" is not a finite number" +
                             (names_.size() > col ? " (column \"" + safe_snippet(names_[col]) + "\")" : ""));
  return v;
}

std::vector<double> CsvTable::column(const std::string& name) const {
  for (std::size_t c = 0; c < names_.size(); ++c) {
    if (names_[c] != name) continue;
    std::vector<double> v(cells_.size());
    for (std::size_t r = 0; r < cells_.size(); ++r) v[r] = number(r, c);
    return v;
  }
  std::string known;
  for (const auto& n : names_) known += (known.empty() ? "\"" : ", \"") + safe_snippet(n) + "\"";
  throw std::runtime_error(path_ + ": no column \"" + safe_snippet(name) + "\"" + did_you_mean(name, names_) +
                           "; its columns are " + known);
}

}  // namespace blocksim
