#include "blocks/generic/lookup_1d.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <utility>

#include "blocks/generic/data_file.hpp"
#include "blocks/generic/interpolation.hpp"
#include "blocks/generic/table_pieces.hpp"
#include "framework/core/csv_table.hpp"
#include "framework/core/diagnostics.hpp"

namespace blocksim::blocks {

namespace {

// The breakpoints and values of a `table` parameter: two columns of a CSV file.
std::pair<Eigen::VectorXd, Eigen::VectorXd> read_table(const nlohmann::json& table) {
  check_data_object(table, {"csv"}, {"x", "y"}, {"x", "y"});
  auto to_vector = [](const std::vector<double>& v) {
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
  };
  try {
    const CsvTable csv = CsvTable::read(table["file"].get<std::string>(), true);
    return {to_vector(csv.column(table["x"].get<std::string>())), to_vector(csv.column(table["y"].get<std::string>()))};
  } catch (const std::runtime_error& e) {
    reject_at(table, "/file", std::string(": ") + e.what());
  }
}

}  // namespace

Lookup1d::Lookup1d(const Settings& s) : events_(s.breakpoint_events) {
  Eigen::VectorXd x, y;
  if (!s.table.empty()) {
    if (s.x || s.y) reject(s.x ? s.x : s.y, "is given with a table: the breakpoints come from one or the other");
    std::tie(x, y) = read_table(s.table);
  } else {
    if (!s.x || !s.y) reject(s.x ? s.y : s.x, "must be given (or a table)");
    x = *s.x;
    y = *s.y;
  }
  // Which parameter a bad table is told at: the file's, or x's and y's.
  const void* const x_at = s.table.empty() ? static_cast<const void*>(&s.x) : &s.table;
  const void* const y_at = s.table.empty() ? static_cast<const void*>(&s.y) : &s.table;
  if (x.size() < 2) throw ParamError(x_at, {}, "needs at least 2 breakpoints, got " + std::to_string(x.size()));
  if (y.size() != x.size())
    throw ParamError(y_at, {},
                     "has " + std::to_string(y.size()) + " values for " + std::to_string(x.size()) + " breakpoints");
  for (Eigen::Index k = 0; k + 1 < x.size(); ++k)
    if (!(x[k] < x[k + 1]))
      throw ParamError(x_at, {},
                       (s.table.empty() ? "" : ": x ") + std::string("must increase strictly: [") + std::to_string(k) +
                           "] = " + fmt_number(x[k]) + ", [" + std::to_string(k + 1) + "] = " + fmt_number(x[k + 1]));
  const auto n = static_cast<std::size_t>(x.size());
  x_first_ = x[0];
  x_last_ = x[x.size() - 1];
  auto at = [&](std::size_t k) { return x[static_cast<Eigen::Index>(k)]; };
  auto val = [&](std::size_t k) { return y[static_cast<Eigen::Index>(k)]; };
  // The pieces inside the table, then the two ends.
  std::vector<Piece> inner;
  double first_slope = 0, last_slope = 0;
  if (s.interpolation == "nearest") {
    for (std::size_t k = 0; k + 1 < n; ++k) edges_.push_back(0.5 * (at(k) + at(k + 1)));
    for (std::size_t k = 1; k + 1 < n; ++k) inner.push_back({edges_[k - 1], val(k)});
    edges_.insert(edges_.begin(), at(0));
    edges_.push_back(at(n - 1));
    inner.insert(inner.begin(), Piece{at(0), val(0)});
    inner.push_back({edges_[n - 1], val(n - 1)});
  } else {
    for (std::size_t k = 0; k < n; ++k) edges_.push_back(at(k));
    const std::vector<double> d = s.interpolation == "pchip"    ? pchip_slopes(x, y)
                                  : s.interpolation == "spline" ? spline_slopes(x, y)
                                                                : std::vector<double>();
    for (std::size_t k = 0; k + 1 < n; ++k) {
      const double h = at(k + 1) - at(k), delta = (val(k + 1) - val(k)) / h;
      if (d.empty()) {
        inner.push_back({at(k), val(k), delta});
      } else {
        inner.push_back(
            {at(k), val(k), d[k], (3 * delta - 2 * d[k] - d[k + 1]) / h, (d[k] + d[k + 1] - 2 * delta) / (h * h)});
      }
    }
    first_slope = d.empty() ? inner.front().c1 : d.front();
    last_slope = d.empty() ? inner.back().c1 : d.back();
  }
  Piece below{x_first_, y[0]}, above{x_last_, y[y.size() - 1]};
  if (s.extrapolation == "linear") {
    below.c1 = s.interpolation == "nearest" ? 0.0 : first_slope;
    above.c1 = s.interpolation == "nearest" ? 0.0 : last_slope;
  }
  below.error = above.error = s.extrapolation == "error";
  pieces_.push_back(below);
  pieces_.insert(pieces_.end(), inner.begin(), inner.end());
  pieces_.push_back(above);
  // pieces_.size() == edges_.size() + 1 (nearest: n + 1 edges; else n).

  const int size = s.size;
  u_ = declare_input("u", size, "size");
  declare_output("y", size, Feedthrough::of({u_}), "size");
  declare_sparsity(JacobianPart::dy_du(0, u_), diagonal_pattern(size));
  if (events_) {
    declare_modes(Eigen::VectorXi::Zero(size));
    std::vector<std::string> names;
    for (int i = 0; i < size; ++i) {
      names.push_back("below[" + std::to_string(i) + "]");
      names.push_back("above[" + std::to_string(i) + "]");
    }
    declare_zero_crossings(std::move(names));
  }
}

double Lookup1d::eval(int piece, double u, double* slope) const {
  const Piece& p = pieces_[static_cast<std::size_t>(piece)];
  if (p.error) {
    // With events the mode is frozen a root-finding tolerance past the table's end.
    const double tol = 1e-9 * std::max(1.0, std::max(std::abs(x_first_), std::abs(x_last_)));
    if (u < x_first_ - tol || u > x_last_ + tol)
      throw SimulationError("lookup_1d: input " + fmt_number(u) + " is outside the table [" + fmt_number(x_first_) +
                            ", " + fmt_number(x_last_) + "] (\"extrapolation\": \"error\")");
  }
  const double d = u - p.base;
  if (slope) *slope = p.c1 + d * (2 * p.c2 + 3 * p.c3 * d);
  return p.c0 + d * (p.c1 + d * (p.c2 + d * p.c3));
}

double Lookup1d::value(const Context& ctx, Eigen::Index i, double* slope) const {
  const double u = ctx.input(u_)[i];
  return eval(events_ ? ctx.mode(static_cast<int>(i)) : piece_of(edges_, u), u, slope);
}

void Lookup1d::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  for (Eigen::Index i = 0; i < y.size(); ++i) y[i] = value(ctx, i, nullptr);
}

// The frozen piece's two ends.
void Lookup1d::calc_zero_crossings(const Context& ctx, Eigen::Ref<Eigen::VectorXd> g) const {
  const auto u = ctx.input(u_);
  for (Eigen::Index i = 0; i < u.size(); ++i)
    piece_crossings(edges_, ctx.mode(static_cast<int>(i)), u[i], g[2 * i], g[2 * i + 1]);
}

bool Lookup1d::update_modes(const Context& ctx, const int* crossed, Eigen::Ref<Eigen::VectorXi> modes,
                            Eigen::Ref<Eigen::VectorXd>) const {
  if (!events_) return false;
  const auto u = ctx.input(u_);
  bool changed = false;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    const int m = next_piece(edges_, modes[i], crossed ? crossed[2 * i] : 0, crossed ? crossed[2 * i + 1] : 0, u[i]);
    changed = changed || m != modes[i];
    modes[i] = m;
  }
  return changed;
}

void Lookup1d::calc_jacobian(const Context& ctx, const BlockJacobian& J) const {
  auto d = J.values(JacobianPart::dy_du(0, u_));
  for (Eigen::Index i = 0; i < d.size(); ++i) value(ctx, i, &d[i]);
}

BlockType Lookup1d::type() {
  ParamList<Settings> p;
  p.add(&Settings::x, ParamSpec::vector("x", std::nullopt, "breakpoints, strictly increasing (at least 2)")
                          .defaults_to("the table's")
                          .example({0.0, 1.0, 2.0}));
  p.add(&Settings::y, ParamSpec::vector("y", std::nullopt, "the values at the breakpoints")
                          .defaults_to("the table's")
                          .example({0.0, 1.0, 4.0}));
  p.add(&Settings::table,
        ParamSpec::object("table", nlohmann::json::object(),
                          "x and y from two columns of a CSV file with a header row: {\"type\": \"csv\", \"file\": "
                          "\"motor.csv\", \"x\": \"speed\", \"y\": \"torque\"} (the file relative to the diagram)"));
  p.add(&Settings::interpolation, ParamSpec::string("interpolation", "linear", {"linear", "nearest", "pchip", "spline"},
                                                    "between breakpoints: straight lines, the nearer value, the "
                                                    "monotone cubic (scipy's PchipInterpolator) or the not-a-knot "
                                                    "cubic spline (scipy's CubicSpline)"));
  p.add(&Settings::extrapolation,
        ParamSpec::string("extrapolation", "clip", {"clip", "linear", "error"},
                          "beyond the table: the end value, the tangent at the end, or a run-time error"));
  p.add(&Settings::size,
        ParamSpec::integer("size", 1, "signal size (the table applies to each element)").at_least(1).at_most(1e6));
  p.add(&Settings::breakpoint_events,
        ParamSpec::boolean("breakpoint_events", true,
                           "locate where the input passes a breakpoint as an event (modes), so the solver does not "
                           "step across a kink"));
  return make_block_type<Lookup1d>("lookup_1d", "table lookup y = f(u) with interpolation and extrapolation",
                                   std::move(p), BlockRole::other);
}

}  // namespace blocksim::blocks
