// A MATLAB MAT-file (version 5) written variable by variable: the format MATLAB's and
// Octave's `load` and `scipy.io.loadmat` read. The file is written under a temporary name
// and renamed by commit(), so it appears whole or not at all; a MatFile destroyed without
// commit() removes it. Errors throw OutputError naming the file.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace blocksim {

class MatFile {
 public:
  explicit MatFile(std::filesystem::path path);
  ~MatFile();
  MatFile(const MatFile&) = delete;
  MatFile& operator=(const MatFile&) = delete;

  // A 1 x n char variable (ASCII).
  void text(const std::string& name, const std::string& ascii);
  // A double matrix, and a 1 x 1 one.
  void matrix(const std::string& name, const Eigen::MatrixXd& m);
  void scalar(const std::string& name, double v) { matrix(name, Eigen::MatrixXd::Constant(1, 1, v)); }
  // A char matrix with one string per row, padded with spaces (MATLAB's char(...) of a list;
  // scipy reads it as an array of strings).
  void strings(const std::string& name, const std::vector<std::string>& rows);

  // A rows x cols double matrix whose columns the caller then writes, in order, with put()
  // (rows * cols values in all).
  void begin_matrix(const std::string& name, std::uint64_t rows, std::uint64_t cols);
  void put(const void* data, std::size_t bytes);

  // Closes the file and renames it into place.
  void commit();

 private:
  void header(const std::string& name, std::uint32_t cls, std::uint64_t rows, std::uint64_t cols, std::uint32_t type,
              std::uint64_t bytes);
  void put32(std::uint32_t v) { put(&v, 4); }
  void pad(std::uint64_t n);
  [[noreturn]] void fail(const std::string& what) const;

  std::filesystem::path path_, tmp_;
  std::FILE* out_ = nullptr;
  std::uint64_t pending_pad_ = 0;  // bytes of the open matrix, padded at the next variable
};

}  // namespace blocksim
