#include "blocks/generic/lookup_2d.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "blocks/generic/data_file.hpp"
#include "blocks/generic/table_pieces.hpp"
#include "framework/core/csv_table.hpp"
#include "framework/core/diagnostics.hpp"

namespace blocksim::blocks {

namespace {

struct Grid {
  Eigen::VectorXd x, y;
  Eigen::MatrixXd z;
};

// A CSV grid: a corner cell and the y breakpoints, then one row per x breakpoint and its z.
Grid read_grid(const nlohmann::json& table) {
  check_data_object(table, {"csv"}, {}, {});
  try {
    const CsvTable csv = CsvTable::read(table["file"].get<std::string>(), false);
    if (csv.rows() < 3 || csv.cols() < 3)
      throw std::runtime_error(csv.path() + ": a grid needs a row of y breakpoints and 2 rows of x and z, each of " +
                               "a corner or x cell and at least 2 values; it has " + std::to_string(csv.rows()) +
                               " rows of " + std::to_string(csv.cols()) + " cells");
    const auto n = static_cast<Eigen::Index>(csv.rows() - 1), m = static_cast<Eigen::Index>(csv.cols() - 1);
    Grid g{Eigen::VectorXd(n), Eigen::VectorXd(m), Eigen::MatrixXd(n, m)};
    for (Eigen::Index c = 0; c < m; ++c) g.y[c] = csv.number(0, static_cast<std::size_t>(c + 1));
    for (Eigen::Index r = 0; r < n; ++r) {
      g.x[r] = csv.number(static_cast<std::size_t>(r + 1), 0);
      for (Eigen::Index c = 0; c < m; ++c)
        g.z(r, c) = csv.number(static_cast<std::size_t>(r + 1), static_cast<std::size_t>(c + 1));
    }
    return g;
  } catch (const std::runtime_error& e) {
    reject_at(table, "/file", std::string(": ") + e.what());
  }
}

// At least 2 breakpoints, strictly increasing; `what` prefixes a message about a table's.
void check_axis(const Eigen::VectorXd& v, const void* at, const std::string& what) {
  if (v.size() < 2) throw ParamError(at, {}, what + "needs at least 2 breakpoints, got " + std::to_string(v.size()));
  for (Eigen::Index k = 0; k + 1 < v.size(); ++k)
    if (!(v[k] < v[k + 1]))
      throw ParamError(at, {},
                       what + "must increase strictly: [" + std::to_string(k) + "] = " + fmt_number(v[k]) + ", [" +
                           std::to_string(k + 1) + "] = " + fmt_number(v[k + 1]));
}

}  // namespace

Lookup2d::Lookup2d(const Settings& s)
    : clip_(s.extrapolation == "clip"), error_(s.extrapolation == "error"), events_(s.breakpoint_events) {
  Grid g;
  const bool from_file = !s.table.empty();
  if (from_file) {
    const char* msg = "is given with a table: the grid comes from one or the other";
    if (s.x) reject(s.x, msg);
    if (s.y) reject(s.y, msg);
    if (s.z) reject(s.z, msg);
    g = read_grid(s.table);
  } else {
    const char* msg = "must be given (or a table)";
    if (!s.x) reject(s.x, msg);
    if (!s.y) reject(s.y, msg);
    if (!s.z) reject(s.z, msg);
    g = {*s.x, *s.y, *s.z};
  }
  check_axis(g.x, from_file ? static_cast<const void*>(&s.table) : &s.x, from_file ? ": x " : "");
  check_axis(g.y, from_file ? static_cast<const void*>(&s.table) : &s.y, from_file ? ": y " : "");
  if (!from_file && (g.z.rows() != g.x.size() || g.z.cols() != g.y.size()))
    reject(s.z, "is " + std::to_string(g.z.rows()) + " x " + std::to_string(g.z.cols()) + ", the grid is " +
                    std::to_string(g.x.size()) + " x " + std::to_string(g.y.size()) + " (a row per x, a column per y)");
  x_.assign(g.x.data(), g.x.data() + g.x.size());
  y_.assign(g.y.data(), g.y.data() + g.y.size());
  z_ = g.z;

  const int size = s.size;
  u1_ = declare_input("u1", size, "size");
  u2_ = declare_input("u2", size, "size");
  declare_output("y", size, Feedthrough::of({u1_, u2_}), "size");
  declare_sparsity(JacobianPart::dy_du(0, u1_), diagonal_pattern(size));
  declare_sparsity(JacobianPart::dy_du(0, u2_), diagonal_pattern(size));
  if (events_) {
    declare_modes(Eigen::VectorXi::Zero(2 * size));
    std::vector<std::string> names;
    for (int i = 0; i < size; ++i)
      for (const char* end : {"u1_below", "u1_above", "u2_below", "u2_above"})
        names.push_back(std::string(end) + "[" + std::to_string(i) + "]");
    declare_zero_crossings(std::move(names));
  }
}

Lookup2d::Coordinate Lookup2d::coordinate(const std::vector<double>& edges, int piece, double u,
                                          const char* input) const {
  const int n = static_cast<int>(edges.size());
  const auto cell = static_cast<std::size_t>(std::clamp(piece - 1, 0, n - 2));
  const double h = edges[cell + 1] - edges[cell];
  Coordinate c{static_cast<Eigen::Index>(cell), (u - edges[cell]) / h, 1.0 / h};
  if (piece > 0 && piece < n) return c;
  if (error_) {
    // With events the piece is frozen a root-finding tolerance past the grid's edge.
    const double lo = edges.front(), hi = edges.back();
    const double tol = 1e-9 * std::max({1.0, std::abs(lo), std::abs(hi)});
    if (u < lo - tol || u > hi + tol)
      throw SimulationError(std::string("lookup_2d: input ") + input + " = " + fmt_number(u) +
                            " is outside the table [" + fmt_number(lo) + ", " + fmt_number(hi) +
                            "] (\"extrapolation\": \"error\")");
  } else if (clip_) {
    c.t = piece == 0 ? 0.0 : 1.0;
    c.dt_du = 0.0;
  }
  return c;
}

double Lookup2d::value(const Context& ctx, Eigen::Index i, double* d1, double* d2) const {
  const double u1 = ctx.input(u1_)[i], u2 = ctx.input(u2_)[i];
  const int m1 = events_ ? ctx.mode(static_cast<int>(2 * i)) : piece_of(x_, u1);
  const int m2 = events_ ? ctx.mode(static_cast<int>(2 * i + 1)) : piece_of(y_, u2);
  const Coordinate a = coordinate(x_, m1, u1, "u1"), b = coordinate(y_, m2, u2, "u2");
  const double z00 = z_(a.cell, b.cell), z10 = z_(a.cell + 1, b.cell);
  const double z01 = z_(a.cell, b.cell + 1), z11 = z_(a.cell + 1, b.cell + 1);
  if (d1) *d1 = ((1 - b.t) * (z10 - z00) + b.t * (z11 - z01)) * a.dt_du;
  if (d2) *d2 = ((1 - a.t) * (z01 - z00) + a.t * (z11 - z10)) * b.dt_du;
  return (1 - a.t) * ((1 - b.t) * z00 + b.t * z01) + a.t * ((1 - b.t) * z10 + b.t * z11);
}

void Lookup2d::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = value(ctx, i, nullptr, nullptr);
}

// The two frozen pieces' ends.
void Lookup2d::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  const auto u1 = ctx.input(u1_), u2 = ctx.input(u2_);
  for (Eigen::Index i = 0; i < u1.size(); ++i) {
    piece_crossings(x_, ctx.mode(static_cast<int>(2 * i)), u1[i], g[4 * i], g[4 * i + 1]);
    piece_crossings(y_, ctx.mode(static_cast<int>(2 * i + 1)), u2[i], g[4 * i + 2], g[4 * i + 3]);
  }
}

bool Lookup2d::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                            Eigen::Ref<Eigen::VectorXd>) const {
  if (!events_) return false;
  const auto u1 = ctx.input(u1_), u2 = ctx.input(u2_);
  bool changed = false;
  for (Eigen::Index k = 0; k < modes.size(); ++k) {
    const std::vector<double>& edges = k % 2 == 0 ? x_ : y_;
    const double u = k % 2 == 0 ? u1[k / 2] : u2[k / 2];
    const int m = next_piece(edges, modes[k], crossed ? crossed[2 * k] : 0, crossed ? crossed[2 * k + 1] : 0, u);
    changed = changed || m != modes[k];
    modes[k] = m;
  }
  return changed;
}

void Lookup2d::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  auto d1 = J.values(JacobianPart::dy_du(0, u1_));
  auto d2 = J.values(JacobianPart::dy_du(0, u2_));
  for (Eigen::Index i = 0; i < d1.size(); ++i) value(ctx, i, &d1[i], &d2[i]);
}

BlockType Lookup2d::type() {
  ParamList<Settings> p;
  p.add(&Settings::x, ParamSpec::vector("x", std::nullopt, "breakpoints along u1, strictly increasing (at least 2)")
                          .defaults_to("the table's")
                          .example({0.0, 1.0}));
  p.add(&Settings::y, ParamSpec::vector("y", std::nullopt, "breakpoints along u2, strictly increasing (at least 2)")
                          .defaults_to("the table's")
                          .example({0.0, 1.0}));
  p.add(&Settings::z,
        ParamSpec::matrix("z", std::nullopt, "the values at the grid's points: a row per x, a column per y")
            .defaults_to("the table's")
            .example({{0.0, 1.0}, {1.0, 2.0}}));
  p.add(&Settings::table, ParamSpec::object("table", nlohmann::json::object(),
                                            "x, y and z from a CSV grid: {\"type\": \"csv\", \"file\": \"map.csv\"}, "
                                            "its first row a corner cell and the y breakpoints, each further row an "
                                            "x breakpoint and its z values (the file relative to the diagram)"));
  p.add(&Settings::extrapolation,
        ParamSpec::string("extrapolation", "clip", {"clip", "linear", "error"},
                          "beyond the grid, along each axis: the edge value, the edge cell continued, or a run-time "
                          "error"));
  p.add(&Settings::size,
        ParamSpec::integer("size", 1, "signal size (the table applies to each element)").at_least(1).at_most(1e6));
  p.add(&Settings::breakpoint_events,
        ParamSpec::boolean("breakpoint_events", true,
                           "locate where an input passes a breakpoint as an event (modes), so the solver does not "
                           "step across the grid's lines"));
  return make_block_type<Lookup2d>("lookup_2d", "bilinear table lookup y = f(u1, u2) over a grid", std::move(p),
                                   BlockRole::other);
}

}  // namespace blocksim::blocks
