// Cubic Hermite interpolation's slopes at the breakpoints, shared by the blocks that
// interpolate tables and time series (lookup_1d, from_file).
#pragma once

#include <Eigen/Core>

#include <vector>

namespace blocksim::blocks {

// The monotone cubic's (Fritsch-Carlson, with the one-sided three-point ends of scipy's
// PchipInterpolator). x strictly increasing, at least 2 points.
std::vector<double> pchip_slopes(const Eigen::VectorXd& x, const Eigen::VectorXd& y);

// The not-a-knot cubic spline's (scipy's CubicSpline default, MATLAB's spline).
std::vector<double> spline_slopes(const Eigen::VectorXd& x, const Eigen::VectorXd& y);

}  // namespace blocksim::blocks
