// MATLAB MAT-file results (version 5, the format `load` in MATLAB and Octave and
// `scipy.io.loadmat` read). Variables:
//   t              rows x 1      the time of every row written
//   event          rows x 1      0 sample, 1 just before an event, 2 just after
//   t_every_K      n x 1         times of signals decimated to every K-th row (if fewer)
//   <signal>       n x width     one per logged signal, named after it with every
//                                character that is not a letter, digit or _ made _
//                                (plant.y -> plant_y, controller/law.u -> controller_law_u)
//   blocksim_info  char          JSON: which variable is which signal (and its time
//                                vector and columns), complete, reason, stats, settings
//
// A version 5 file cannot be appended to (each variable's size comes before its data), so
// while the run goes this sink keeps each column in an unnamed temporary file next to the
// target; at the end it writes the MAT file through libmatio (MatFile: a temporary name,
// then renamed), so the file appears whole or not at all. matio writes a version 5 variable
// only whole (Mat_VarWriteInfo/Data are not supported for version 5, and
// Mat_VarWriteAppend writes version 7.3, which scipy.io.loadmat cannot read), so the end of
// a run holds one variable (its rows x width doubles) in memory at a time; --format hdf5
// stays bounded for runs of very many rows. A version 5 variable holds at most 4 GiB; a
// larger one is an error that suggests --format hdf5.
#pragma once

#include <filesystem>
#include <memory>

#include "framework/solve/result_sink.hpp"
#include "framework/output/run_description.hpp"

namespace blocksim {

class MatSink final : public ResultSink {
 public:
  MatSink(std::filesystem::path path, const RunDescription& description);
  ~MatSink() override;
  void begin(const LogLayout& layout) override;
  void write(const RowBlock& rows) override;
  void finish(const SimulationResult& r) override;

 private:
  struct Impl;
  std::unique_ptr<Impl> p_;
};

// A valid MATLAB variable name for a signal ("controller/law.u" -> "controller_law_u").
std::string mat_variable_name(const std::string& signal);

}  // namespace blocksim
