#include "framework/output/h5_file.hpp"

#include <hdf5.h>

#include <cstdio>
#include <type_traits>

#include "framework/solve/result_sink.hpp"
#include "framework/output/safe_files.hpp"

namespace blocksim {

static_assert(std::is_same_v<hid_t, std::int64_t>, "HDF5 >= 1.10: hid_t is a 64-bit integer");

H5File::H5File(const std::filesystem::path& path) : path_(path) {
  // A temporary name of its own, created exclusively (never through a link), renamed over
  // path at commit.
  tmp_ = temp_name_beside(path);
  id_ = H5Fcreate(tmp_.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT);
  if (id_ < 0) throw OutputError("cannot create " + path_.string() + " (HDF5)");
}

H5File::~H5File() {
  if (id_ >= 0) {
    H5Fclose(id_);
    std::remove(tmp_.c_str());
  }
}

void H5File::matrix(const std::string& name, const Eigen::MatrixXd& m) {
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm = m;
  const hsize_t dims[2] = {static_cast<hsize_t>(m.rows()), static_cast<hsize_t>(m.cols())};
  write(name, H5Screate_simple(2, dims, nullptr), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, rm.data());
}

void H5File::column(const std::string& name, const std::vector<double>& v) {
  const hsize_t dims[1] = {v.size()};
  write(name, H5Screate_simple(1, dims, nullptr), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.data());
}

void H5File::column(const std::string& name, const std::vector<std::int64_t>& v) {
  const hsize_t dims[1] = {v.size()};
  write(name, H5Screate_simple(1, dims, nullptr), H5T_STD_I64LE, H5T_NATIVE_INT64, v.data());
}

void H5File::strings(const std::string& name, const std::vector<std::string>& v) {
  std::vector<const char*> p;
  for (const auto& s : v) p.push_back(s.c_str());
  const hsize_t dims[1] = {v.size()};
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  write(name, H5Screate_simple(1, dims, nullptr), type, type, p.data());
  H5Tclose(type);
}

void H5File::scalar(const std::string& name, double v) {
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(id_, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
  const bool ok = a >= 0 && H5Awrite(a, H5T_NATIVE_DOUBLE, &v) >= 0;
  if (a >= 0) H5Aclose(a);
  H5Sclose(space);
  if (!ok) throw OutputError("cannot write attribute " + name + " to " + path_.string());
}

void H5File::attribute(const std::string& name, const std::string& text) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(id_, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  const char* p = text.c_str();
  const bool ok = a >= 0 && H5Awrite(a, type, &p) >= 0;
  if (a >= 0) H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
  if (!ok) throw OutputError("cannot write attribute " + name + " to " + path_.string());
}

void H5File::commit() {
  const hid_t id = id_;
  id_ = -1;
  if (H5Fclose(id) < 0) {
    std::remove(tmp_.c_str());
    throw OutputError("cannot write " + path_.string() + " (HDF5)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) {
    std::remove(tmp_.c_str());
    throw OutputError("cannot rename " + tmp_.string() + " to " + path_.string() + ": " + ec.message());
  }
}

void H5File::write(const std::string& name, std::int64_t space, std::int64_t file_type, std::int64_t mem_type,
                   const void* data) {
  const hid_t d = H5Dcreate2(id_, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const bool ok = d >= 0 && H5Dwrite(d, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) >= 0;
  if (d >= 0) H5Dclose(d);
  H5Sclose(space);
  if (!ok) throw OutputError("cannot write " + name + " to " + path_.string() + " (HDF5)");
}

}  // namespace blocksim
