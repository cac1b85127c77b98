// lookup_1d: y = f(u) from a table of breakpoints x and values y, element-wise. The table
//   is inline (`x`, `y`) or two columns of a CSV file (`table`: {"type": "csv", "file":
//   "motor.csv", "x": "speed", "y": "torque"}, the file relative to the diagram).
//   inputs: u (size `size`); outputs: y (same size), direct feedthrough. No states.
//   interpolation: "linear" (default), "nearest" (the value of the nearer breakpoint;
//     halfway between two, the upper one), "pchip" (monotone cubic Hermite: the
//     Fritsch-Carlson slopes of scipy.interpolate.PchipInterpolator), "spline" (the
//     not-a-knot cubic spline of scipy.interpolate.CubicSpline).
//   extrapolation beyond [x0, x_last]: "clip" (the end value, default), "linear" (the
//     tangent at the end), "error" (the run fails, naming the block, the value and the range).
//   With breakpoint_events (default): one mode per element, the table's piece u is in,
//     frozen between events, so y is smooth while the solver steps; zero crossings at the
//     piece's two ends locate where u passes a breakpoint (for "nearest", a midpoint).
//   Analytic partial derivatives: dy/du is the piece's slope.
#pragma once

#include <optional>
#include <vector>

#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Lookup1d final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    std::optional<Eigen::VectorXd> x, y;
    nlohmann::json table;
    std::string interpolation, extrapolation;
    int size;
    bool breakpoint_events;
  };
  explicit Lookup1d(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  // The table as pieces between edges e_0 < ... < e_{m-1}: piece j covers [e_{j-1}, e_j)
  // (piece 0 everything below e_0, piece m everything from e_{m-1} on), a cubic in
  // d = u - base: c0 + c1 d + c2 d^2 + c3 d^3.
  struct Piece {
    double base = 0, c0 = 0, c1 = 0, c2 = 0, c3 = 0;
    bool error = false;  // extrapolation "error": u must not be here
  };
  double eval(int piece, double u, double* slope) const;
  double value(const Context& ctx, Eigen::Index i, double* slope) const;

  std::vector<double> edges_;
  std::vector<Piece> pieces_;
  double x_first_, x_last_;
  bool events_;
  int u_;
};

}  // namespace blocksim::blocks
