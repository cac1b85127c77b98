// A MATLAB MAT-file (version 5) written variable by variable through libmatio: the format
// MATLAB's and Octave's `load` and `scipy.io.loadmat` read. The file is written under a
// temporary name of its own and renamed by commit(), so it appears whole or not at all; a
// MatFile destroyed without commit() removes it. Errors throw OutputError naming the file.
#pragma once

#include <Eigen/Core>

#include <cstdint>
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
  // A rows x cols double matrix from column-major data (rows * cols values).
  void matrix(const std::string& name, const double* data, std::uint64_t rows, std::uint64_t cols);
  // A char matrix with one string per row, padded with spaces (MATLAB's char(...) of a list;
  // scipy reads it as an array of strings).
  void strings(const std::string& name, const std::vector<std::string>& rows);

  // Closes the file and renames it into place.
  void commit();

 private:
  void write(const std::string& name, int cls, int type, std::uint64_t rows, std::uint64_t cols, std::uint64_t bytes,
             const void* data);
  [[noreturn]] void fail(const std::string& what) const;
  void discard();

  std::filesystem::path path_, tmp_;
  int fd_ = -1;          // the temporary file as created exclusively, to check matio wrote that file
  void* mat_ = nullptr;  // matio's mat_t*, opaque here so that users need not include matio.h
};

}  // namespace blocksim
