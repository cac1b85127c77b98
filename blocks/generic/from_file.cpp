#include "blocks/generic/from_file.hpp"

#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <mutex>

#include "blocks/generic/data_file.hpp"
#include "blocks/generic/interpolation.hpp"
#include "framework/core/csv_table.hpp"
#include "framework/core/diagnostics.hpp"

namespace blocksim::blocks {

namespace {

struct Series {
  std::vector<double> t;
  Eigen::MatrixXd v;  // a row per time
};

Series read_csv(const nlohmann::json& data) {
  check_data_object(data, {"csv", "hdf5"}, {"time", "columns"}, {"columns"}, {"columns"});
  const auto& cols = data["columns"];
  if (!cols.is_array() || cols.empty()) reject_at(data, "/columns", "must be a non-empty list of column names");
  for (std::size_t j = 0; j < cols.size(); ++j)
    if (!cols[j].is_string()) reject_at(data, "/columns/" + std::to_string(j), "must be a column name (a string)");
  try {
    const CsvTable csv = CsvTable::read(data["file"].get<std::string>(), true);
    Series s;
    s.t = csv.column(data.value("time", "t"));
    s.v.resize(static_cast<Eigen::Index>(s.t.size()), static_cast<Eigen::Index>(cols.size()));
    for (std::size_t j = 0; j < cols.size(); ++j) {
      const std::vector<double> c = csv.column(cols[j].get<std::string>());
      s.v.col(static_cast<Eigen::Index>(j)) = Eigen::Map<const Eigen::VectorXd>(c.data(), s.v.rows());
    }
    return s;
  } catch (const std::runtime_error& e) {
    reject_at(data, "/file", std::string(": ") + e.what());
  }
}

// The HDF5 library as Debian builds it is not thread-safe: one reader at a time.
std::mutex& hdf5_mutex() {
  static std::mutex m;
  return m;
}

// A float64 dataset of `file` as rows x columns (a 1-D dataset is one column).
Eigen::MatrixXd read_dataset(hid_t file, const std::string& path, const std::string& file_name) {
  if (path.empty() || path[0] != '/')
    throw std::runtime_error("the dataset \"" + safe_snippet(path) + "\" must be an absolute path (\"/signals/x\")");
  // H5Dopen of a path whose groups are missing fails; H5LTpath_valid needs the high-level
  // library, so check each link from the root.
  for (std::size_t pos = path.find('/', 1);; pos = path.find('/', pos + 1)) {
    const std::string prefix = path.substr(0, pos);
    if (prefix.size() > 1 && H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0)
      throw std::runtime_error(file_name + ": no dataset \"" + safe_snippet(path) + "\"");
    if (pos == std::string::npos) break;
  }
  const hid_t d = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  if (d < 0) throw std::runtime_error(file_name + ": \"" + safe_snippet(path) + "\" is not a dataset");
  const hid_t type = H5Dget_type(d), space = H5Dget_space(d);
  const bool is_float = H5Tget_class(type) == H5T_FLOAT;
  const int rank = H5Sget_simple_extent_ndims(space);
  hsize_t dims[2] = {0, 1};
  if (rank == 1 || rank == 2) H5Sget_simple_extent_dims(space, dims, nullptr);
  H5Tclose(type);
  H5Sclose(space);
  std::string problem;
  if (!is_float)
    problem = "is not a dataset of floating-point numbers";
  else if (rank != 1 && rank != 2)
    problem = "has " + std::to_string(rank) + " dimensions (1 or 2 are read)";
  else if (dims[0] == 0 || dims[1] == 0)
    problem = "is empty";
  else if (dims[0] * dims[1] > (hsize_t{1} << 28))
    problem = "is too large (more than 2^28 numbers)";
  // Row-major in the file: read into the transpose of a column-major matrix.
  Eigen::MatrixXd m;
  if (problem.empty()) {
    m.resize(static_cast<Eigen::Index>(dims[1]), static_cast<Eigen::Index>(dims[0]));
    if (H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, m.data()) < 0) problem = "cannot be read";
  }
  H5Dclose(d);
  if (!problem.empty()) throw std::runtime_error(file_name + ": \"" + safe_snippet(path) + "\" " + problem);
  return m.transpose();
}

Series read_hdf5(const nlohmann::json& data) {
  check_data_object(data, {"csv", "hdf5"}, {"time", "dataset"}, {"dataset"});
  const std::string file = data["file"].get<std::string>();
  try {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec)) throw std::runtime_error(file + ": no such file");
    const std::lock_guard<std::mutex> lock(hdf5_mutex());
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    if (H5Fis_hdf5(file.c_str()) <= 0) throw std::runtime_error(file + ": not an HDF5 file");
    const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) throw std::runtime_error(file + ": cannot be opened as an HDF5 file");
    Series s;
    Eigen::MatrixXd t;
    try {
      t = read_dataset(f, data.value("time", "/t"), file);
      s.v = read_dataset(f, data["dataset"].get<std::string>(), file);
    } catch (...) {
      H5Fclose(f);
      throw;
    }
    H5Fclose(f);
    if (t.cols() != 1)
      throw std::runtime_error(file + ": the time dataset has " + std::to_string(t.cols()) + " columns");
    if (t.rows() != s.v.rows())
      throw std::runtime_error(file + ": " + std::to_string(t.rows()) + " times, the dataset has " +
                               std::to_string(s.v.rows()) + " rows");
    s.t.assign(t.data(), t.data() + t.rows());
    for (Eigen::Index k = 0; k < t.rows(); ++k)
      if (!std::isfinite(t(k, 0)) || !s.v.row(k).allFinite())
        throw std::runtime_error(file + ": row " + std::to_string(k) + " is not finite");
    return s;
  } catch (const std::runtime_error& e) {
    reject_at(data, "/file", std::string(": ") + e.what());
  }
}

}  // namespace

FromFile::FromFile(const Settings& s)
    : zoh_(s.interpolation == "zoh"),
      pchip_(s.interpolation == "pchip"),
      clip_(s.extrapolation == "clip"),
      error_(s.extrapolation == "error") {
  const auto& data = s.data;
  // Each reader checks the object (read_hdf5 refuses a type that is neither).
  Series series = data.value("type", nlohmann::json()) == "csv" ? read_csv(data) : read_hdf5(data);
  times_ = std::move(series.t);
  values_ = std::move(series.v);
  // Times increase strictly but at a jump (a time twice: left and right values).
  const std::size_t n = times_.size();
  for (std::size_t k = 1; k < n; ++k) {
    const bool jump = times_[k] == times_[k - 1];
    if (!(times_[k] >= times_[k - 1]) || (jump && k >= 2 && times_[k - 2] == times_[k]))
      reject_at(data, "/file",
                ": times must increase (a time may appear twice, a jump): row " + std::to_string(k) + " has t = " +
                    fmt_number(times_[k]) + " after " + fmt_number(times_[k - 1]) + (jump ? " twice" : ""));
    if (jump) breakpoints_.push_back(times_[k]);
  }
  if (n - breakpoints_.size() < 2 && !zoh_)
    reject_at(data, "/file", ": needs at least 2 distinct times to interpolate (\"zoh\" holds a single sample)");
  if (zoh_) {
    breakpoints_ = times_;
    breakpoints_.erase(std::unique(breakpoints_.begin(), breakpoints_.end()), breakpoints_.end());
  }
  if (pchip_) {
    // Slopes on each stretch between jumps; a stretch of one sample is flat.
    slopes_ = Eigen::MatrixXd::Zero(values_.rows(), values_.cols());
    std::size_t a = 0;
    while (a < n) {
      std::size_t b = a + 1;
      while (b < n && times_[b] != times_[b - 1]) ++b;
      if (b - a >= 2) {
        const auto len = static_cast<Eigen::Index>(b - a), at = static_cast<Eigen::Index>(a);
        const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(times_.data() + a, len);
        for (Eigen::Index j = 0; j < values_.cols(); ++j) {
          const std::vector<double> d = pchip_slopes(x, values_.col(j).segment(at, len));
          slopes_.col(j).segment(at, len) = Eigen::Map<const Eigen::VectorXd>(d.data(), len);
        }
      }
      a = b;
    }
  }
  declare_output("y", static_cast<int>(values_.cols()), Feedthrough::none(), "len(columns)");
}

void FromFile::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  const double t = ctx.time();
  const auto n = static_cast<Eigen::Index>(times_.size());
  const double first = times_.front(), last = times_.back();
  if (error_ && (t < first - 1e-9 * std::max(1.0, std::abs(first)) || t > last + 1e-9 * std::max(1.0, std::abs(last))))
    throw SimulationError("from_file: t = " + fmt_number(t) + " is outside the data's times [" + fmt_number(first) +
                          ", " + fmt_number(last) + "] (\"extrapolation\": \"error\")");
  // The last sample at or before t (at a jump, the one after it), by bisection.
  Eigen::Index k = static_cast<Eigen::Index>(std::upper_bound(times_.begin(), times_.end(), t) - times_.begin()) - 1;
  if (zoh_ || n == 1) {
    y = values_.row(std::max<Eigen::Index>(k, 0)).transpose();
    return;
  }
  if (k < 0 || k >= n - 1) {
    const bool before = k < 0;
    if (clip_) {
      y = values_.row(before ? 0 : n - 1).transpose();
      return;
    }
    k = before ? 0 : n - 2;  // the end segment, continued
    if (!pchip_ && times_[k + 1] == times_[k]) k += before ? 1 : -1;
  }
  const double t0 = times_[static_cast<std::size_t>(k)], t1 = times_[static_cast<std::size_t>(k + 1)];
  const double h = t1 - t0, s = (t - t0) / h;
  if (!pchip_ || (t < first || t > last)) {
    // Straight lines (and pchip's extrapolation: the end sample's tangent).
    if (pchip_) {
      const Eigen::Index e = t < first ? 0 : n - 1;
      y = values_.row(e).transpose() + (t - times_[static_cast<std::size_t>(e)]) * slopes_.row(e).transpose();
    } else {
      // (exact on a constant stretch and at the sample itself, as (1 - s) a + s b is not)
      y = (values_.row(k) + s * (values_.row(k + 1) - values_.row(k))).transpose();
    }
    return;
  }
  // The cubic Hermite piece on [t0, t1].
  const double h00 = (1 + 2 * s) * (1 - s) * (1 - s), h10 = s * (1 - s) * (1 - s);
  const double h01 = s * s * (3 - 2 * s), h11 = s * s * (s - 1);
  y = (h00 * values_.row(k) + h10 * h * slopes_.row(k) + h01 * values_.row(k + 1) + h11 * h * slopes_.row(k + 1))
          .transpose();
}

void FromFile::time_breakpoints(double, double, std::vector<double>& out) const {
  out.insert(out.end(), breakpoints_.begin(), breakpoints_.end());
}

BlockType FromFile::type() {
  ParamList<Settings> p;
  ParamSpec data =
      ParamSpec::object("data", nlohmann::json::object(),
                        "the file: {\"type\": \"csv\", \"file\": \"measured.csv\", \"time\": \"t\", \"columns\": "
                        "[\"tau[0]\"]} or {\"type\": \"hdf5\", \"file\": \"signals.h5\", \"time\": \"/t\", "
                        "\"dataset\": \"/signals/plant.y\"}, relative to the diagram, inside its folder");
  data.default_value.reset();  // required: a file is the point
  p.add(&Settings::data, std::move(data));
  p.add(&Settings::interpolation, ParamSpec::string("interpolation", "linear", {"linear", "zoh", "pchip"},
                                                    "between samples: straight lines, each sample held until the "
                                                    "next, or the monotone cubic (scipy's PchipInterpolator)"));
  p.add(&Settings::extrapolation,
        ParamSpec::string("extrapolation", "clip", {"clip", "linear", "error"},
                          "outside the data's times: the end values, the end segment continued, or a run-time error"));
  return make_block_type<FromFile>("from_file", "a time series read from a CSV or HDF5 file (replay a measurement)",
                                   std::move(p), BlockRole::source);
}

}  // namespace blocksim::blocks
