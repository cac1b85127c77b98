#include "framework/analysis/jacobian_check.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "framework/core/diagnostics.hpp"
#include "framework/core/params.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {
namespace {

// A row whose entries and derivative are all below this is measured against it: an error
// of 1e-12 on an entry the truth has at 0 is no error.
constexpr double kRowFloor = 1e-6;

double step_for(double v) { return std::cbrt(std::numeric_limits<double>::epsilon()) * std::max(std::abs(v), 1.0); }

// A part of a block's partial derivatives as a dense matrix (zero when absent).
Eigen::MatrixXd dense_part(const JacobianLayout& L, const JacobianPart& which, const double* vals, int rows, int cols) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(rows, cols);
  const auto& q = L.part(which);
  if (q.offset < 0) return m;
  if (q.pattern) {
    for (std::size_t k = 0; k < q.pattern->size(); ++k)
      m((*q.pattern)[k].first, (*q.pattern)[k].second) += vals[q.offset + static_cast<long>(k)];
  } else {
    m = Eigen::Map<const Eigen::MatrixXd>(vals + q.offset, q.rows, q.cols);
  }
  return m;
}

}  // namespace

JacobianComparison compare_jacobian(RunContext& ctx, double t, const Eigen::VectorXd& x, int keep, int max_columns,
                                    const std::vector<double>& state_scale) {
  const CompiledDiagram& d = ctx.diagram();
  const int n = d.size();
  JacobianComparison out;
  out.t = t;
  out.n = n;
  if (n == 0) return out;
  const SparsePattern& p = ctx.jacobian_pattern();
  out.nnz = p.nnz();
  std::vector<double> values(static_cast<std::size_t>(p.nnz()));
  if (state_scale.size() != 0 && state_scale.size() != static_cast<std::size_t>(n))
    throw std::logic_error("compare_jacobian: one scale per state");
  if (ctx.jacobian(t, x.data(), state_scale.empty() ? nullptr : state_scale.data(), values.data()) != 0)
    throw SimulationError("check-jacobian: the Jacobian at t = " + fmt_number(t) + " failed: " + ctx.last_fault());
  std::vector<int> cols;
  if (n <= max_columns) {
    for (int j = 0; j < n; ++j) cols.push_back(j);
  } else {
    for (int k = 0; k < max_columns; ++k) cols.push_back(static_cast<int>(static_cast<long>(k) * n / max_columns));
  }
  out.columns_checked = static_cast<int>(cols.size());
  // Assembled and differenced columns, then the row scales over the checked columns.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, static_cast<Eigen::Index>(cols.size()));
  Eigen::MatrixXd D = A;
  std::vector<char> in_pattern(static_cast<std::size_t>(n) * cols.size(), 0);
  Eigen::VectorXd xp = x, fp(n), fm(n);
  for (std::size_t c = 0; c < cols.size(); ++c) {
    const int j = cols[c];
    for (int k = p.colptr[static_cast<std::size_t>(j)]; k < p.colptr[static_cast<std::size_t>(j) + 1]; ++k) {
      const int r = p.rowidx[static_cast<std::size_t>(k)];
      A(r, static_cast<Eigen::Index>(c)) = values[static_cast<std::size_t>(k)];
      in_pattern[c * static_cast<std::size_t>(n) + static_cast<std::size_t>(r)] = 1;
    }
    const double h = step_for(x[j]);
    xp[j] = x[j] + h;
    const int r1 = ctx.rhs(t, xp.data(), fp.data());
    xp[j] = x[j] - h;
    const int r2 = ctx.rhs(t, xp.data(), fm.data());
    xp[j] = x[j];
    if (r1 != 0 || r2 != 0)
      throw SimulationError("check-jacobian: the right-hand side failed next to t = " + fmt_number(t) + ": " +
                            ctx.last_fault());
    D.col(static_cast<Eigen::Index>(c)) = (fp - fm) / (2 * h);
  }
  Eigen::VectorXd f0(n);
  if (ctx.rhs(t, x.data(), f0.data()) != 0)
    throw SimulationError("check-jacobian: the right-hand side failed at t = " + fmt_number(t) + ": " +
                          ctx.last_fault());
  const Eigen::VectorXd scale = A.cwiseAbs()
                                    .rowwise()
                                    .maxCoeff()
                                    .cwiseMax(D.cwiseAbs().rowwise().maxCoeff())
                                    .cwiseMax(f0.cwiseAbs())
                                    .cwiseMax(kRowFloor);
  std::vector<JacobianEntryError> all;
  for (std::size_t c = 0; c < cols.size(); ++c)
    for (int r = 0; r < n; ++r) {
      const double a = A(r, static_cast<Eigen::Index>(c)), dd = D(r, static_cast<Eigen::Index>(c));
      const double e = std::abs(a - dd) / scale[r];
      if (!in_pattern[c * static_cast<std::size_t>(n) + static_cast<std::size_t>(r)] && e > 1e-6) ++out.outside_pattern;
      if (e > 0) all.push_back({r, cols[c], a, dd, e});
    }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.error > b.error; });
  if (!all.empty()) out.max_error = all.front().error;
  if (static_cast<int>(all.size()) > keep) all.resize(static_cast<std::size_t>(keep));
  out.worst = std::move(all);
  return out;
}

std::vector<JacobianComparison> check_jacobian_along_run(const CompiledDiagram& d, const SimulationSettings& s,
                                                         int points, int keep) {
  std::vector<JacobianComparison> out;
  points = std::max(points, 1);
  for (int k = 0; k < points; ++k) {
    const double t = points == 1 ? s.t_start : s.t_start + (s.t_final - s.t_start) * k / (points - 1);
    RunContext ctx(d);
    Eigen::VectorXd x(d.size());
    if (k == 0) {
      ctx.reset();
      d.initial_state(x);
      ctx.update_modes(t, x, nullptr);
    } else {
      SimulationSettings run = s;
      run.t_final = t;
      const SimulationResult r = simulate(ctx, run);  // leaves ctx at t with the run's modes
      if (!r.complete)
        throw SimulationError("check-jacobian: the run to t = " + fmt_number(t) + " failed: " + r.failure);
      x = r.x_final;
    }
    std::vector<double> scale = state_tolerances(s, d);
    for (double& v : scale) v /= s.solver.rtol;
    out.push_back(compare_jacobian(ctx, t, x, keep, 2000, scale));
  }
  return out;
}

BlockJacobianCheck check_block_jacobian(const Block& b, double t, const Eigen::VectorXd& x,
                                        const std::vector<Eigen::VectorXd>& inputs, const Eigen::VectorXi& modes) {
  if (!b.has_jacobian()) throw std::logic_error("check_block_jacobian: the block has no partial derivatives");
  const int nx = b.num_states(), ni = b.num_inputs(), no = b.num_outputs();
  std::vector<std::unique_ptr<ScratchBase>> scratch;
  std::vector<ScratchBase*> ptrs;
  for (int i = 0; i < b.num_scratch(); ++i) {
    scratch.push_back(b.make_scratch(i));
    ptrs.push_back(scratch.back().get());
  }
  std::vector<Eigen::VectorXd> u = inputs;
  std::vector<InputSlot> slots;
  for (int i = 0; i < ni; ++i) slots.push_back({u[static_cast<std::size_t>(i)].data(), b.input_port(i).size});
  Eigen::VectorXd xv = x;
  Eigen::VectorXi mv = modes;
  const Context ctx(t, xv.data(), nx, slots.data(), mv.data(), static_cast<int>(mv.size()), ptrs.data());
  const JacobianLayout L(b, true);
  std::vector<double> vals(static_cast<std::size_t>(L.total), 0.0);
  b.calc_jacobian(ctx, BlockJacobian(L, vals.data()));

  // Central differences of everything, column by column: [d/dx, d/du_0, d/du_1, ...].
  auto eval = [&](Eigen::VectorXd& f, std::vector<Eigen::VectorXd>& y) {
    f.resize(nx);
    b.calc_derivatives(ctx, f);
    for (int p = 0; p < no; ++p) {
      y[static_cast<std::size_t>(p)].resize(b.output_port(p).size);
      b.calc_output(p, ctx, y[static_cast<std::size_t>(p)]);
    }
  };
  Eigen::VectorXd fp, fm;
  std::vector<Eigen::VectorXd> yp(static_cast<std::size_t>(no)), ym(static_cast<std::size_t>(no));
  auto differences = [&](double& v, int col, Eigen::MatrixXd& Fx, std::vector<Eigen::MatrixXd>& Yx) {
    const double v0 = v, h = step_for(v0);
    v = v0 + h;
    eval(fp, yp);
    v = v0 - h;
    eval(fm, ym);
    v = v0;
    Fx.col(col) = (fp - fm) / (2 * h);
    for (int p = 0; p < no; ++p)
      Yx[static_cast<std::size_t>(p)].col(col) =
          (yp[static_cast<std::size_t>(p)] - ym[static_cast<std::size_t>(p)]) / (2 * h);
  };
  // Differenced (D) and assembled (A) parts, by rows: the derivatives, then each output.
  struct Part {
    std::string name;
    int row_group;  // 0: derivatives, 1 + p: output p
    Eigen::MatrixXd A, D;
    bool declared;
  };
  std::vector<Part> parts;
  {
    Eigen::MatrixXd Fx = Eigen::MatrixXd::Zero(nx, nx);
    std::vector<Eigen::MatrixXd> Yx;
    for (int p = 0; p < no; ++p) Yx.push_back(Eigen::MatrixXd::Zero(b.output_port(p).size, nx));
    for (int j = 0; j < nx; ++j) differences(xv[j], j, Fx, Yx);
    parts.push_back({"dxdot/dx", 0, dense_part(L, JacobianPart::dxdot_dx(), vals.data(), nx, nx), Fx, true});
    for (int p = 0; p < no; ++p)
      parts.push_back({"d" + b.output_port(p).name + "/dx", 1 + p,
                       dense_part(L, JacobianPart::dy_dx(p), vals.data(), b.output_port(p).size, nx),
                       Yx[static_cast<std::size_t>(p)], true});
  }
  for (int i = 0; i < ni; ++i) {
    const int m = b.input_port(i).size;
    Eigen::MatrixXd Fu = Eigen::MatrixXd::Zero(nx, m);
    std::vector<Eigen::MatrixXd> Yu;
    for (int p = 0; p < no; ++p) Yu.push_back(Eigen::MatrixXd::Zero(b.output_port(p).size, m));
    for (int k = 0; k < m; ++k) differences(u[static_cast<std::size_t>(i)][k], k, Fu, Yu);
    const std::string in = b.input_port(i).name;
    parts.push_back({"dxdot/d" + in, 0, dense_part(L, JacobianPart::dxdot_du(i), vals.data(), nx, m), Fu, true});
    for (int p = 0; p < no; ++p) {
      const auto& ft = b.output_port(p).feedthrough;
      const bool reads = std::find(ft.begin(), ft.end(), i) != ft.end();
      Eigen::MatrixXd A = reads ? dense_part(L, JacobianPart::dy_du(p, i), vals.data(), b.output_port(p).size, m)
                                : Eigen::MatrixXd::Zero(b.output_port(p).size, m);
      parts.push_back({"d" + b.output_port(p).name + "/d" + in + (reads ? "" : " (not read directly)"), 1 + p, A,
                       Yu[static_cast<std::size_t>(p)], reads});
    }
  }
  // Row scales over every part of a row group.
  std::vector<Eigen::VectorXd> scale(static_cast<std::size_t>(1 + no));
  scale[0] = Eigen::VectorXd::Constant(nx, kRowFloor);
  for (int p = 0; p < no; ++p)
    scale[static_cast<std::size_t>(1 + p)] = Eigen::VectorXd::Constant(b.output_port(p).size, kRowFloor);
  for (const auto& q : parts)
    for (Eigen::Index r = 0; r < q.A.rows(); ++r) {
      double& s = scale[static_cast<std::size_t>(q.row_group)][r];
      if (q.A.cols() > 0) s = std::max({s, q.A.row(r).cwiseAbs().maxCoeff(), q.D.row(r).cwiseAbs().maxCoeff()});
    }
  BlockJacobianCheck out;
  for (const auto& q : parts) {
    double e = 0.0;
    for (Eigen::Index r = 0; r < q.A.rows(); ++r)
      for (Eigen::Index c = 0; c < q.A.cols(); ++c)
        e = std::max(e, std::abs(q.A(r, c) - q.D(r, c)) / scale[static_cast<std::size_t>(q.row_group)][r]);
    out.parts.emplace_back(q.name, e);
    if (out.worst_part.empty() || e > out.max_error) {
      out.max_error = e;
      out.worst_part = q.name;
    }
  }
  return out;
}

nlohmann::json to_json(const JacobianComparison& c, const CompiledDiagram& d) {
  nlohmann::json worst = nlohmann::json::array();
  for (const auto& e : c.worst)
    worst.push_back({{"row", e.row},
                     {"col", e.col},
                     {"row_state", d.describe_state(e.row)},
                     {"col_state", d.describe_state(e.col)},
                     {"assembled", e.assembled},
                     {"differenced", e.differenced},
                     {"error", e.error}});
  return {{"t", c.t},
          {"states", c.n},
          {"nnz", c.nnz},
          {"columns_checked", c.columns_checked},
          {"max_error", c.max_error},
          {"outside_pattern", c.outside_pattern},
          {"worst", worst}};
}

}  // namespace blocksim
