#include "framework/output/csv_sink.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>

#include "framework/output/safe_files.hpp"

namespace blocksim {

namespace {
std::string os_error(const std::string& what, const std::filesystem::path& p) {
  return what + " " + p.string() + ": " + std::strerror(errno);
}
}  // namespace

CsvSink::CsvSink(std::filesystem::path path) : path_(std::move(path)) {
  fd_ = create_new_file(path_);  // never through a file or link already there
}

CsvSink::~CsvSink() {
  if (fd_ >= 0) ::close(fd_);
}

void CsvSink::put(const char* data, std::size_t n) { write_all(fd_, data, n, path_); }

void CsvSink::begin(const LogLayout& layout) {
  layout_ = layout;
  std::string header = "t,event";
  for (const auto& c : layout.columns) header += "," + c;
  header += "\n";
  put(header.data(), header.size());
}

std::size_t format_csv_rows(const RowBlock& rows, const LogLayout& layout, std::vector<char>& out) {
  // At most 24 characters per number plus a separator: the buffer only ever grows, and
  // the text is written into it in place.
  const std::size_t per_row = (static_cast<std::size_t>(rows.width()) + 2) * 26 + 2;
  if (out.size() < rows.size() * per_row) out.resize(rows.size() * per_row);
  char* p = out.data();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    p = std::to_chars(p, p + 32, rows.t(i)).ptr;
    *p++ = ',';
    *p++ = static_cast<char>('0' + static_cast<int>(rows.kind(i)));
    const double* v = rows.row(i);
    const long g = rows.grid(i);
    for (const auto& s : layout.signals) {
      const bool due = LogLayout::due(s.every, g);
      for (int c = 0; c < s.width; ++c) {
        *p++ = ',';
        if (due) p = std::to_chars(p, p + 32, v[s.first + c]).ptr;
      }
    }
    *p++ = '\n';
  }
  return static_cast<std::size_t>(p - out.data());
}

void CsvSink::write(const RowBlock& rows) {
  const std::size_t n = format_csv_rows(rows, layout_, buf_);
  put(buf_.data(), n);
}

void CsvSink::finish(const SimulationResult&) {
  if (fd_ < 0) return;
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw OutputError(os_error("cannot write", path_));
}

}  // namespace blocksim
