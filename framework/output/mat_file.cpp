#include "framework/output/mat_file.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "framework/solve/result_sink.hpp"
#include "framework/output/safe_files.hpp"

#include <unistd.h>

namespace blocksim {

namespace {
// MAT-file version 5 data types and array classes (MathWorks, "MAT-File Format").
constexpr std::uint32_t miINT8 = 1, miINT32 = 5, miUINT32 = 6, miDOUBLE = 9, miMATRIX = 14, miUTF8 = 16;
constexpr std::uint32_t mxCHAR_CLASS = 4, mxDOUBLE_CLASS = 6;
}  // namespace

MatFile::MatFile(std::filesystem::path path) : path_(std::move(path)) {
  TempFile t = create_temp_beside(path_);  // a name of its own, renamed over path_ at commit
  tmp_ = t.path;
  out_ = ::fdopen(t.fd, "wb");
  if (!out_) {
    ::close(t.fd);
    std::remove(tmp_.c_str());
    fail("cannot create");
  }
  char head[128];
  std::memset(head, ' ', 116);
  const std::string text =
      std::string("MATLAB 5.0 MAT-file, Platform: GLNXA64, Created by: blocksim ") + BLOCKSIM_VERSION;
  std::memcpy(head, text.data(), std::min<std::size_t>(text.size(), 116));
  std::memset(head + 116, 0, 8);       // no subsystem data
  head[124] = 0x00, head[125] = 0x01;  // version 0x0100
  head[126] = 'I', head[127] = 'M';    // written little-endian
  put(head, sizeof head);
}

MatFile::~MatFile() {
  if (out_) {
    std::fclose(out_);
    std::remove(tmp_.c_str());
  }
}

void MatFile::fail(const std::string& what) const {
  throw OutputError(what + " " + path_.string() + ": " + std::strerror(errno));
}

void MatFile::put(const void* p, std::size_t n) {
  if (std::fwrite(p, 1, n, out_) != n) fail("cannot write");
}

void MatFile::pad(std::uint64_t n) {
  static const char zeros[8] = {};
  put(zeros, static_cast<std::size_t>((8 - n % 8) % 8));
}

void MatFile::header(const std::string& name, std::uint32_t cls, std::uint64_t rows, std::uint64_t cols,
                     std::uint32_t type, std::uint64_t bytes) {
  pad(pending_pad_);
  pending_pad_ = 0;
  const std::uint64_t name_bytes = name.size() + (8 - name.size() % 8) % 8;
  const std::uint64_t total = 16 + 16 + 8 + name_bytes + 8 + bytes + (8 - bytes % 8) % 8;
  if (total >= (std::uint64_t{1} << 32) || rows >= (std::uint64_t{1} << 31) || cols >= (std::uint64_t{1} << 31))
    throw OutputError("variable " + name +
                      " is larger than a version 5 MAT-file can hold (4 GiB); "
                      "use --format hdf5 for runs this long, or decimate the signal (\"every\")");
  put32(miMATRIX);
  put32(static_cast<std::uint32_t>(total));
  put32(miUINT32);
  put32(8);
  put32(cls);
  put32(0);
  put32(miINT32);
  put32(8);
  put32(static_cast<std::uint32_t>(rows));
  put32(static_cast<std::uint32_t>(cols));
  put32(miINT8);
  put32(static_cast<std::uint32_t>(name.size()));
  put(name.data(), name.size());
  pad(name.size());
  put32(type);
  put32(static_cast<std::uint32_t>(bytes));
}

void MatFile::text(const std::string& name, const std::string& ascii) {
  header(name, mxCHAR_CLASS, 1, ascii.size(), miUTF8, ascii.size());
  put(ascii.data(), ascii.size());
  pending_pad_ = ascii.size();
}

void MatFile::strings(const std::string& name, const std::vector<std::string>& rows) {
  std::size_t width = 0;
  for (const auto& r : rows) width = std::max(width, r.size());
  // Column-major, UTF-8 one byte per ASCII character.
  std::string data(rows.size() * width, ' ');
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t j = 0; j < rows[i].size(); ++j) data[j * rows.size() + i] = rows[i][j];
  header(name, mxCHAR_CLASS, rows.size(), width, miUTF8, data.size());
  put(data.data(), data.size());
  pending_pad_ = data.size();
}

void MatFile::begin_matrix(const std::string& name, std::uint64_t rows, std::uint64_t cols) {
  header(name, mxDOUBLE_CLASS, rows, cols, miDOUBLE, rows * cols * 8);
  pending_pad_ = 0;  // whole doubles: already aligned
}

void MatFile::matrix(const std::string& name, const Eigen::MatrixXd& m) {
  begin_matrix(name, static_cast<std::uint64_t>(m.rows()), static_cast<std::uint64_t>(m.cols()));
  if (m.size() > 0) put(m.data(), static_cast<std::size_t>(m.size()) * sizeof(double));  // column-major, as MAT
}

void MatFile::commit() {
  pad(pending_pad_);
  pending_pad_ = 0;
  std::FILE* f = out_;
  out_ = nullptr;
  if (std::fclose(f) != 0) {
    std::remove(tmp_.c_str());
    fail("cannot write");
  }
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) {
    std::remove(tmp_.c_str());
    throw OutputError("cannot rename " + tmp_.string() + " to " + path_.string() + ": " + ec.message());
  }
}

}  // namespace blocksim
