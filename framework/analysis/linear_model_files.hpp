// A linear model (blocksim linearize) as a MAT-file or an HDF5 file, beside its JSON:
//   A, B, C, D   the matrices (HDF5: row-major datasets, so h5py's A[i][j] is A(i, j);
//                MATLAB's h5read shows them transposed, load() of the MAT file does not)
//   x            the operating point's state (n x 1)
//   t            the time of the point
//   states, inputs, outputs   names, one per row (MAT: char matrices padded with spaces;
//                HDF5: variable-length string datasets)
#pragma once

#include <filesystem>

#include "framework/analysis/linearize.hpp"

namespace blocksim {

// Both throw OutputError naming the file; the file appears whole or not at all.
void write_linear_model_mat(const LinearModel& m, const std::filesystem::path& path);
void write_linear_model_hdf5(const LinearModel& m, const std::filesystem::path& path);

}  // namespace blocksim
