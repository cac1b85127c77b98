// lookup_2d: y = f(u1, u2), bilinear interpolation of a table z over the grid of
//   breakpoints x (along u1) and y (along u2), element-wise. z has one row per x and one
//   column per y. The table is inline (`x`, `y`, `z`) or a CSV grid (`table`: {"type":
//   "csv", "file": "map.csv"}, relative to the diagram): the first row is a corner cell
//   (any text) and the y breakpoints, each further row an x breakpoint and its z values.
//   inputs: u1, u2 (size `size`); outputs: y (same size), direct feedthrough. No states.
//   extrapolation beyond the grid, along each axis: "clip" (the edge value, default),
//     "linear" (the edge cell's bilinear form continued), "error" (the run fails, naming
//     the input, the value and the range).
//   With breakpoint_events (default): two modes per element (the pieces of the x and y
//     axes u1 and u2 are in), frozen between events, and four zero crossings at those
//     pieces' ends, so the solver does not step across the grid's lines.
//   Analytic partial derivatives dy/du1 and dy/du2.
#pragma once

#include <optional>
#include <vector>

#include "framework/core/registry.hpp"

namespace blocksim::blocks {

class Lookup2d final : public Block {
 public:
  Timing timing() const override { return Timing::inherits; }
  struct Settings {
    std::optional<Eigen::VectorXd> x, y;
    std::optional<Eigen::MatrixXd> z;
    nlohmann::json table;
    std::string extrapolation;
    int size;
    bool breakpoint_events;
  };
  explicit Lookup2d(const Settings& s);
  void calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override;
  void calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const override;
  bool update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                    Eigen::Ref<Eigen::VectorXd> x) const override;
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context& ctx, const BlockJacobian& J) const override;
  static BlockType type();

 private:
  // The cell an axis's piece j interpolates in and the input's coordinate there (0 at the
  // cell's lower breakpoint, 1 at its upper one); dt_du its derivative (0 where clipped).
  struct Coordinate {
    Eigen::Index cell;
    double t, dt_du;
  };
  Coordinate coordinate(const std::vector<double>& edges, int piece, double u, const char* input) const;
  double value(const Context& ctx, Eigen::Index i, double* d1, double* d2) const;

  std::vector<double> x_, y_;
  Eigen::MatrixXd z_;
  bool clip_, error_, events_;
  int u1_, u2_;
};

}  // namespace blocksim::blocks
