#include "framework/output/mat_file.hpp"

#include <matio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "framework/output/safe_files.hpp"
#include "framework/solve/result_sink.hpp"

namespace blocksim {

MatFile::MatFile(std::filesystem::path path) : path_(std::move(path)) {
  // create_temp_beside makes a file of a name of its own (O_EXCL, never a link); matio then
  // opens that name again, and commit() checks that what it wrote is still this file.
  TempFile t = create_temp_beside(path_);
  tmp_ = t.path;
  fd_ = t.fd;
  const std::string header = std::string("MATLAB 5.0 MAT-file, Platform: GLNXA64, Created by: blocksim ") +
                             BLOCKSIM_VERSION + " with matio " + MATIO_VERSION_STR;
  mat_ = Mat_CreateVer(tmp_.c_str(), header.c_str(), MAT_FT_MAT5);
  if (!mat_) {
    discard();
    fail("cannot create");
  }
}

MatFile::~MatFile() { discard(); }

void MatFile::discard() {
  if (mat_) Mat_Close(static_cast<mat_t*>(mat_)), mat_ = nullptr;
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
    std::remove(tmp_.c_str());
  }
}

void MatFile::fail(const std::string& what) const {
  throw OutputError(what + " " + path_.string() + (errno ? std::string(": ") + std::strerror(errno) : ""));
}

void MatFile::write(const std::string& name, int cls, int type, std::uint64_t rows, std::uint64_t cols,
                    std::uint64_t bytes, const void* data) {
  // A version 5 variable's size is a 32-bit field (the tag, the flags, the dimensions and the
  // name come before the data).
  const std::uint64_t name_bytes = name.size() + (8 - name.size() % 8) % 8;
  if (64 + name_bytes + bytes >= (std::uint64_t{1} << 32) || rows >= (std::uint64_t{1} << 31) ||
      cols >= (std::uint64_t{1} << 31))
    throw OutputError("variable " + name +
                      " is larger than a version 5 MAT-file can hold (4 GiB); "
                      "use --format hdf5 for runs this long, or decimate the signal (\"every\")");
  std::size_t dims[2] = {static_cast<std::size_t>(rows), static_cast<std::size_t>(cols)};
  // matio takes a non-const pointer but with MAT_F_DONT_COPY_DATA only reads it for writing;
  // Mat_VarFree leaves data it does not own alone.
  matvar_t* v = Mat_VarCreate(name.c_str(), static_cast<matio_classes>(cls), static_cast<matio_types>(type), 2, dims,
                              const_cast<void*>(data), MAT_F_DONT_COPY_DATA);
  if (!v) fail("cannot describe variable " + name + " of");
  errno = 0;
  const int err = Mat_VarWrite(static_cast<mat_t*>(mat_), v, MAT_COMPRESSION_NONE);
  Mat_VarFree(v);
  if (err != 0) fail("cannot write variable " + name + " to");
}

void MatFile::text(const std::string& name, const std::string& ascii) {
  write(name, MAT_C_CHAR, MAT_T_UTF8, 1, ascii.size(), ascii.size(), ascii.data());
}

void MatFile::strings(const std::string& name, const std::vector<std::string>& rows) {
  std::size_t width = 0;
  for (const auto& r : rows) width = std::max(width, r.size());
  // Column-major, one byte per ASCII character.
  std::string data(rows.size() * width, ' ');
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t j = 0; j < rows[i].size(); ++j) data[j * rows.size() + i] = rows[i][j];
  write(name, MAT_C_CHAR, MAT_T_UTF8, rows.size(), width, data.size(), data.data());
}

void MatFile::matrix(const std::string& name, const double* data, std::uint64_t rows, std::uint64_t cols) {
  static const double none = 0;  // matio wants a pointer even for an empty matrix
  write(name, MAT_C_DOUBLE, MAT_T_DOUBLE, rows, cols, rows * cols * sizeof(double), rows * cols > 0 ? data : &none);
}

void MatFile::matrix(const std::string& name, const Eigen::MatrixXd& m) {
  matrix(name, m.data(), static_cast<std::uint64_t>(m.rows()), static_cast<std::uint64_t>(m.cols()));  // column-major
}

void MatFile::commit() {
  auto* m = static_cast<mat_t*>(mat_);
  mat_ = nullptr;
  errno = 0;
  if (Mat_Close(m) != 0) {
    discard();
    fail("cannot write");
  }
  struct stat mine {
  }, there{};
  if (::fstat(fd_, &mine) != 0 || ::lstat(tmp_.c_str(), &there) != 0 || !S_ISREG(there.st_mode) ||
      mine.st_ino != there.st_ino || mine.st_dev != there.st_dev) {
    discard();
    errno = 0;
    fail("the temporary file " + tmp_.string() + " was replaced while writing");
  }
  ::close(fd_);
  fd_ = -1;
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) {
    std::remove(tmp_.c_str());
    throw OutputError("cannot rename " + tmp_.string() + " to " + path_.string() + ": " + ec.message());
  }
}

}  // namespace blocksim
