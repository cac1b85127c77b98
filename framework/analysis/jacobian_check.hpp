// Checks of partial derivatives against central differences: a diagram's assembled
// Jacobian against its right-hand side, and one block's calc_jacobian against its own
// calc functions. What `blocksim check-jacobian` prints and the tests assert.
//
// The error of an entry is |assembled - differenced| over the larger of the largest
// magnitude in its row (of either matrix) and |f_i| (what an entry is for states of unit
// size): central differences are good to ~1e-10 of that, forward differences (blocks
// without derivatives) to ~1e-6.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "framework/core/block.hpp"
#include "framework/solve/run_context.hpp"
#include "framework/solve/settings.hpp"

namespace blocksim {

struct JacobianEntryError {
  int row = 0, col = 0;
  double assembled = 0.0, differenced = 0.0, error = 0.0;
};

struct JacobianComparison {
  double t = 0.0;
  int n = 0;
  int columns_checked = 0;
  double max_error = 0.0;
  std::vector<JacobianEntryError> worst;  // largest error first
  long nnz = 0;                           // of the assembled pattern
  // Entries the differences see outside the assembled pattern (a structure error).
  long outside_pattern = 0;
};

// The assembled Jacobian at (t, x) (the context's modes and segment as they are) against
// central differences of the right-hand side. Checks every column when n <= max_columns,
// else max_columns evenly spaced ones. Keeps the `keep` worst entries.
// `state_scale` (or empty): each state's typical magnitude for the forward differences of
// blocks without derivatives (check_jacobian_along_run gives atol_j / rtol, where the
// absolute tolerance takes over).
JacobianComparison compare_jacobian(RunContext& ctx, double t, const Eigen::VectorXd& x, int keep = 10,
                                    int max_columns = 2000, const std::vector<double>& state_scale = {});

// Runs the diagram and compares at `points` instants spread over the run (t_start
// included). Throws SimulationError when the run fails before the last point.
std::vector<JacobianComparison> check_jacobian_along_run(const CompiledDiagram& d, const SimulationSettings& s,
                                                         int points, int keep = 10);

// One block's partial derivatives at (t, x, u) with `modes`: calc_jacobian (or, for a
// block without it, the engine's forward differences) against central differences of its
// calc functions. The largest error of each part, by name ("dxdot/dx", "dy/du" with port
// names), and the worst overall.
struct BlockJacobianCheck {
  std::vector<std::pair<std::string, double>> parts;
  double max_error = 0.0;
  std::string worst_part;
};
BlockJacobianCheck check_block_jacobian(const Block& b, double t, const Eigen::VectorXd& x,
                                        const std::vector<Eigen::VectorXd>& inputs, const Eigen::VectorXi& modes);

nlohmann::json to_json(const JacobianComparison& c, const CompiledDiagram& d);

}  // namespace blocksim
