// A small HDF5 file writer: datasets (matrices, columns of numbers, lists of strings) and
// attributes of the root group, written to a temporary file and renamed into place by
// commit(), so the file appears whole or not at all. The linear model files and a sweep's
// summary.h5 are written with it.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace blocksim {

class H5File {
 public:
  // Throws OutputError when the file cannot be created.
  explicit H5File(const std::filesystem::path& path);
  ~H5File();
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;

  // A 2-D dataset, row-major (h5py's A[i][j] is A(i, j)).
  void matrix(const std::string& name, const Eigen::MatrixXd& m);
  // 1-D datasets.
  void column(const std::string& name, const std::vector<double>& v);
  void column(const std::string& name, const std::vector<std::int64_t>& v);
  void strings(const std::string& name, const std::vector<std::string>& v);  // UTF-8, variable length
  // Attributes of the root group.
  void scalar(const std::string& name, double v);
  void attribute(const std::string& name, const std::string& text);
  // Closes the file and renames it into place; throws OutputError.
  void commit();

 private:
  void write(const std::string& name, std::int64_t space, std::int64_t file_type, std::int64_t mem_type,
             const void* data);
  std::filesystem::path path_, tmp_;
  std::int64_t id_ = -1;
};

}  // namespace blocksim
