#include "framework/output/csv_sink.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>

#include "framework/core/params.hpp"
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
  bytes_ = header.size();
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
  std::size_t done = 0;
  while (done < n) {
    const ssize_t w = ::write(fd_, buf_.data() + done, n - done);
    if (w < 0 && errno == EINTR) continue;
    if (w < 0) {
      // A full disk or a file-size limit: the file is cut back to its last whole row (a
      // reader never sees half a number), and the message says what it keeps.
      const int err = errno;
      std::size_t keep = done, kept_rows = 0;
      while (keep > 0 && buf_[keep - 1] != '\n') --keep;
      for (std::size_t i = 0; i < keep; ++i) kept_rows += buf_[i] == '\n';
      const bool cut = ::ftruncate(fd_, static_cast<off_t>(bytes_ + keep)) == 0;
      rows_ += kept_rows;
      std::string msg = "cannot write " + path_.string() + ": " + std::strerror(err);
      if (err == ENOSPC || err == EFBIG || err == EDQUOT) msg += " (a full disk, a quota or a file-size limit)";
      msg += cut ? "; it keeps its first " + std::to_string(rows_) + " rows" +
                       (rows_ > 0 ? ", to t = " + fmt_number(kept_rows > 0 ? rows.t(kept_rows - 1) : last_t_) : "")
                 : "; its last row may be cut short";
      throw OutputError(msg);
    }
    done += static_cast<std::size_t>(w);
  }
  bytes_ += n;
  rows_ += rows.size();
  if (rows.size() > 0) last_t_ = rows.t(rows.size() - 1);
}

void CsvSink::finish(const SimulationResult&) {
  if (fd_ < 0) return;
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw OutputError(os_error("cannot write", path_));
}

}  // namespace blocksim
