#include "framework/analysis/linear_model_files.hpp"

#include <vector>

#include "framework/output/h5_file.hpp"
#include "framework/output/mat_file.hpp"
#include "framework/solve/result_sink.hpp"

namespace blocksim {

namespace {

// The variables of both files, through a writer with matrix, scalar, strings and commit.
template <class File>
void write_model(File& f, const LinearModel& m) {
  f.matrix("A", m.A);
  f.matrix("B", m.B);
  f.matrix("C", m.C);
  f.matrix("D", m.D);
  f.matrix("x", m.x);
  f.scalar("t", m.t);
  f.strings("states", m.states);
  f.strings("inputs", m.inputs);
  f.strings("outputs", m.outputs);
  f.commit();
}

}  // namespace

void write_linear_model_mat(const LinearModel& m, const std::filesystem::path& path) {
  MatFile f(path);
  write_model(f, m);
}

void write_linear_model_hdf5(const LinearModel& m, const std::filesystem::path& path) {
  H5File f(path);
  write_model(f, m);
}

}  // namespace blocksim
