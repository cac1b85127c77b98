#include "framework/solve/jacobian.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "framework/core/diagnostics.hpp"
#include "framework/core/params.hpp"
#include "framework/solve/run_context.hpp"

namespace blocksim {
namespace {

// A block whose parts would need more than this many doubles (dense, 400 MB) cannot take
// part; its type should declare sparsity patterns.
constexpr long kMaxBlockValues = 50'000'000;

// The entries of one part grouped by row: for row r, (value index, column) pairs.
std::vector<std::vector<std::pair<long, int>>> by_row(const JacobianLayout::Part& q, long base) {
  std::vector<std::vector<std::pair<long, int>>> rows(static_cast<std::size_t>(q.rows));
  if (q.offset < 0) return rows;
  if (q.pattern) {
    for (std::size_t k = 0; k < q.pattern->size(); ++k) {
      const auto [r, c] = (*q.pattern)[k];
      rows[static_cast<std::size_t>(r)].emplace_back(base + q.offset + static_cast<long>(k), c);
    }
  } else {
    for (int c = 0; c < q.cols; ++c)
      for (int r = 0; r < q.rows; ++r)
        rows[static_cast<std::size_t>(r)].emplace_back(base + q.offset + static_cast<long>(c) * q.rows + r, c);
  }
  return rows;
}

}  // namespace

DiagramJacobian::DiagramJacobian(RunContext& rc) : rc_(rc) {
  make_members();
  build_rows();
  mark_live_inputs();
  build_csc();
}

void DiagramJacobian::make_members() {
  const CompiledDiagram& d = rc_.d_;
  const std::size_t nb = d.w_.blocks.size();
  // Who takes part: blocks with states, and blocks with an output in the derivatives'
  // schedule.
  member_of_.assign(nb, -1);
  std::vector<std::vector<int>> ports(nb);
  for (const auto& n : d.rhs_order_) ports[static_cast<std::size_t>(n.block)].push_back(n.port);
  std::vector<int> first_slot(nb);
  int slot = 0, max_in = 0, max_out = 0, max_x = 0;
  for (std::size_t b = 0; b < nb; ++b) {
    first_slot[b] = slot;
    const Block& blk = *d.w_.blocks[b];
    slot += blk.num_inputs();
    if (blk.num_states() == 0 && ports[b].empty()) continue;
    Member m;
    m.block = static_cast<int>(b);
    m.analytic = blk.has_jacobian();
    m.layout = std::make_unique<JacobianLayout>(blk, m.analytic);
    if (m.layout->total > kMaxBlockValues)
      throw SimulationError("block \"" + d.w_.names[b] + "\" (" + d.w_.types[b] + ") has " +
                            std::to_string(blk.num_states()) +
                            " states and inputs and outputs whose partial "
                            "derivatives, dense, would take " +
                            fmt_number(8.0 * static_cast<double>(m.layout->total) / 1e9) +
                            " GB: run it with --jacobian dq (up to 5000 states) or --solver adams");
    m.data = static_cast<long>(vals_.size());
    vals_.resize(vals_.size() + static_cast<std::size_t>(m.layout->total), 0.0);
    m.ports = ports[b];
    int yoff = 0, in_total = 0;
    for (int p : m.ports) {
      m.port_value.push_back(yoff);
      yoff += blk.output_port(p).size;
    }
    for (int i = 0; i < blk.num_inputs(); ++i) in_total += blk.input_port(i).size;
    m.first_slot = first_slot[b];
    if (!m.analytic) {
      max_x = std::max(max_x, blk.num_states());
      max_in = std::max(max_in, in_total);
      max_out = std::max(max_out, yoff);
    }
    member_of_[b] = static_cast<int>(members_.size());
    members_.push_back(std::move(m));
  }
  std::size_t max_inputs = 1;
  for (const auto& b : d.w_.blocks) max_inputs = std::max(max_inputs, static_cast<std::size_t>(b->num_inputs()));
  xbuf_.resize(static_cast<std::size_t>(std::max(max_x, 1)));
  f0_.resize(xbuf_.size());
  f1_.resize(xbuf_.size());
  ubuf_.resize(static_cast<std::size_t>(std::max(max_in, 1)));
  y0_.resize(static_cast<std::size_t>(std::max(max_out, 1)));
  y1_.resize(y0_.size());
  slots_.resize(max_inputs);
}

void DiagramJacobian::build_rows() {
  const CompiledDiagram& d = rc_.d_;
  const int nx = d.nx_;
  // Rows: every element of the outputs in the schedule, in order, then the states.
  signal_row_.assign(static_cast<std::size_t>(d.signal_size_), -1);
  for (const auto& n : d.rhs_order_)
    for (int k = 0; k < n.size; ++k) signal_row_[static_cast<std::size_t>(n.offset + k)] = num_signal_rows_++;
  const int nrows = num_signal_rows_ + nx;
  term_start_.assign(1, 0);
  pat_start_.assign(1, 0);
  std::vector<char> mark(static_cast<std::size_t>(std::max(nx, 1)), 0);
  std::vector<int> cols;
  // Adds row r's terms from its (value, column) entries of one part, and their columns.
  auto add_terms = [&](const std::vector<std::pair<long, int>>& entries, int src_offset, int own_x) {
    for (const auto& [value, c] : entries) {
      if (src_offset < 0) {  // a column of the block's own states
        const int col = own_x + c;
        terms_.push_back({value, -1 - col});
        if (!mark[static_cast<std::size_t>(col)]) mark[static_cast<std::size_t>(col)] = 1, cols.push_back(col);
        continue;
      }
      const int src = signal_row_[static_cast<std::size_t>(src_offset + c)];
      if (src < 0) throw std::logic_error("DiagramJacobian: an input's source is not in the schedule");
      if (pat_start_[static_cast<std::size_t>(src) + 1] == pat_start_[static_cast<std::size_t>(src)]) continue;
      terms_.push_back({value, src});
      for (long q = pat_start_[static_cast<std::size_t>(src)]; q < pat_start_[static_cast<std::size_t>(src) + 1]; ++q) {
        const int col = pat_cols_[static_cast<std::size_t>(q)];
        if (!mark[static_cast<std::size_t>(col)]) mark[static_cast<std::size_t>(col)] = 1, cols.push_back(col);
      }
    }
  };
  auto close_row = [&]() {
    std::sort(cols.begin(), cols.end());
    for (int c : cols) {
      pat_cols_.push_back(c);
      mark[static_cast<std::size_t>(c)] = 0;
    }
    cols.clear();
    term_start_.push_back(static_cast<long>(terms_.size()));
    pat_start_.push_back(static_cast<long>(pat_cols_.size()));
  };
  for (const auto& n : d.rhs_order_) {
    const auto b = static_cast<std::size_t>(n.block);
    const Member& m = members_[static_cast<std::size_t>(member_of_[b])];
    const Block& blk = *d.w_.blocks[b];
    const auto own = by_row(m.layout->part(JacobianPart::dy_dx(n.port)), m.data);
    std::vector<std::pair<int, std::vector<std::vector<std::pair<long, int>>>>> through;
    for (int i : blk.output_port(n.port).feedthrough) {
      const int so = d.in_offset_[b][static_cast<std::size_t>(i)];
      if (so < 0 || std::any_of(through.begin(), through.end(), [&](const auto& t) { return t.first == i; })) continue;
      through.emplace_back(i, by_row(m.layout->part(JacobianPart::dy_du(n.port, i)), m.data));
    }
    for (int r = 0; r < n.size; ++r) {
      add_terms(own[static_cast<std::size_t>(r)], -1, d.x_offset_[b]);
      for (const auto& [i, rows] : through)
        add_terms(rows[static_cast<std::size_t>(r)], d.in_offset_[b][static_cast<std::size_t>(i)], 0);
      close_row();
    }
  }
  for (int b : d.stateful_) {
    const auto bb = static_cast<std::size_t>(b);
    const Member& m = members_[static_cast<std::size_t>(member_of_[bb])];
    const Block& blk = *d.w_.blocks[bb];
    const auto own = by_row(m.layout->part(JacobianPart::dxdot_dx()), m.data);
    std::vector<std::pair<int, std::vector<std::vector<std::pair<long, int>>>>> inputs;
    for (int i = 0; i < blk.num_inputs(); ++i)
      if (d.in_offset_[bb][static_cast<std::size_t>(i)] >= 0 && blk.derivatives_read_inputs())
        inputs.emplace_back(i, by_row(m.layout->part(JacobianPart::dxdot_du(i)), m.data));
    for (int r = 0; r < blk.num_states(); ++r) {
      const int row = d.x_offset_[bb] + r;
      if (!mark[static_cast<std::size_t>(row)])
        mark[static_cast<std::size_t>(row)] = 1, cols.push_back(row);  // diagonal
      add_terms(own[static_cast<std::size_t>(r)], -1, d.x_offset_[bb]);
      for (const auto& [i, rows] : inputs)
        add_terms(rows[static_cast<std::size_t>(r)], d.in_offset_[bb][static_cast<std::size_t>(i)], 0);
      close_row();
    }
  }
  if (static_cast<int>(pat_start_.size()) != nrows + 1) throw std::logic_error("DiagramJacobian: row count");
  pat_vals_.assign(pat_cols_.size(), 0.0);
}

void DiagramJacobian::mark_live_inputs() {
  const CompiledDiagram& d = rc_.d_;
  // Inputs worth differencing: connected to a signal that depends on the states.
  for (Member& m : members_) {
    const auto b = static_cast<std::size_t>(m.block);
    for (int i = 0; i < d.w_.blocks[b]->num_inputs(); ++i) {
      const int so = d.in_offset_[b][static_cast<std::size_t>(i)];
      const int r = so < 0 ? -1 : signal_row_[static_cast<std::size_t>(so)];
      const int size = d.w_.blocks[b]->input_port(i).size;
      m.live_input.push_back(r >= 0 &&
                             pat_start_[static_cast<std::size_t>(r + size)] > pat_start_[static_cast<std::size_t>(r)]);
    }
  }
}

void DiagramJacobian::build_csc() {
  const CompiledDiagram& d = rc_.d_;
  const int nx = d.nx_;
  work_.assign(static_cast<std::size_t>(std::max(nx, 1)), 0.0);

  // CSC of the state rows.
  pattern_.n = nx;
  pattern_.colptr.assign(static_cast<std::size_t>(nx) + 1, 0);
  const long first = pat_start_[static_cast<std::size_t>(num_signal_rows_)];
  for (long q = first; q < pat_start_.back(); ++q)
    ++pattern_.colptr[static_cast<std::size_t>(pat_cols_[static_cast<std::size_t>(q)]) + 1];
  for (int c = 0; c < nx; ++c)
    pattern_.colptr[static_cast<std::size_t>(c) + 1] += pattern_.colptr[static_cast<std::size_t>(c)];
  pattern_.rowidx.assign(static_cast<std::size_t>(pattern_.colptr.back()), 0);
  csc_index_.assign(static_cast<std::size_t>(pat_start_.back() - first), 0);
  std::vector<int> fill(pattern_.colptr.begin(), pattern_.colptr.end() - 1);
  for (int r = 0; r < nx; ++r) {  // rows in increasing order: each column's rows come sorted
    const auto row = static_cast<std::size_t>(num_signal_rows_ + r);
    for (long q = pat_start_[row]; q < pat_start_[row + 1]; ++q) {
      const int c = pat_cols_[static_cast<std::size_t>(q)];
      const int at = fill[static_cast<std::size_t>(c)]++;
      pattern_.rowidx[static_cast<std::size_t>(at)] = r;
      csc_index_[static_cast<std::size_t>(q - first)] = at;
    }
  }
}

int DiagramJacobian::evaluate(double t, const double* x, const double* state_scale, double* values) {
  ++evaluations_;
  RunContext& rc = rc_;
  const CompiledDiagram& d = rc.d_;
  rc.eval_nodes(d.rhs_order_, t, x);
  for (Member& m : members_) {
    std::fill(vals_.begin() + m.data, vals_.begin() + m.data + m.layout->total, 0.0);
    if (m.analytic) {
      const auto b = static_cast<std::size_t>(m.block);
      d.w_.blocks[b]->calc_jacobian(rc.ctx_[b], BlockJacobian(*m.layout, vals_.data() + m.data));
    } else {
      difference(m, state_scale);
    }
  }
  // Rows in order: each reads only rows before it.
  const int nrows = static_cast<int>(pat_start_.size()) - 1;
  double* w = work_.data();
  const double* vals = vals_.data();
  for (int r = 0; r < nrows; ++r) {
    const auto ru = static_cast<std::size_t>(r);
    for (long k = term_start_[ru]; k < term_start_[ru + 1]; ++k) {
      const Term& tm = terms_[static_cast<std::size_t>(k)];
      const double v = vals[tm.value];
      if (v == 0.0) continue;
      if (tm.src < 0) {
        w[-1 - tm.src] += v;
        continue;
      }
      const auto s = static_cast<std::size_t>(tm.src);
      for (long q = pat_start_[s]; q < pat_start_[s + 1]; ++q)
        w[pat_cols_[static_cast<std::size_t>(q)]] += v * pat_vals_[static_cast<std::size_t>(q)];
    }
    for (long q = pat_start_[ru]; q < pat_start_[ru + 1]; ++q) {
      double& acc = w[pat_cols_[static_cast<std::size_t>(q)]];
      pat_vals_[static_cast<std::size_t>(q)] = acc;
      acc = 0.0;
    }
  }
  const long first = pat_start_[static_cast<std::size_t>(num_signal_rows_)];
  bool finite = true;
  for (long q = first; q < pat_start_.back(); ++q) {
    const double v = pat_vals_[static_cast<std::size_t>(q)];
    finite = finite && std::isfinite(v);
    values[csc_index_[static_cast<std::size_t>(q - first)]] = v;
  }
  if (finite) return 0;
  for (int r = 0; r < d.nx_; ++r) {
    const auto row = static_cast<std::size_t>(num_signal_rows_ + r);
    for (long q = pat_start_[row]; q < pat_start_[row + 1]; ++q)
      if (!std::isfinite(pat_vals_[static_cast<std::size_t>(q)])) {
        rc.fault_ = "the Jacobian entry (" + d.describe_state(r) + ", " +
                    d.describe_state(pat_cols_[static_cast<std::size_t>(q)]) +
                    ") is not finite at t = " + fmt_number(t);
        return 1;
      }
  }
  return 1;
}

void DiagramJacobian::difference(Member& m, const double* state_scale) {
  RunContext& rc = rc_;
  const CompiledDiagram& d = rc.d_;
  const auto b = static_cast<std::size_t>(m.block);
  const Block& blk = *d.w_.blocks[b];
  const JacobianLayout& L = *m.layout;
  const int nx = blk.num_states(), x0 = d.x_offset_[b];
  double* vals = vals_.data() + m.data;
  const double srur = std::sqrt(std::numeric_limits<double>::epsilon());

  // A private copy of the block's context: its own state and input copies to perturb.
  Context ctx = rc.ctx_[b];
  const double* x = rc.ctx_[b].state().data();
  std::copy(x, x + nx, xbuf_.begin());
  int at = 0;
  for (int i = 0; i < blk.num_inputs(); ++i) {
    const InputSlot& s = rc.slots_[static_cast<std::size_t>(m.first_slot + i)];
    std::copy(s.data, s.data + s.size, ubuf_.begin() + at);
    slots_[static_cast<std::size_t>(i)] = {ubuf_.data() + at, s.size};
    at += s.size;
  }
  ctx.set_state(xbuf_.data());
  ctx.set_inputs(slots_.data());
  Eigen::Map<Eigen::VectorXd> f0(f0_.data(), nx), f1(f1_.data(), nx);
  if (nx > 0) {
    blk.calc_derivatives(ctx, f0);
    ++block_evals_;
  }
  for (std::size_t k = 0; k < m.ports.size(); ++k) {
    const int p = m.ports[k];
    const double* y = rc.signals_.data() + d.out_offset_[b][static_cast<std::size_t>(p)];
    std::copy(y, y + blk.output_port(p).size, y0_.begin() + m.port_value[k]);
  }
  // Perturbs one value, evaluates what it can change and writes column `col` of the parts.
  auto column = [&](double& v, double typical, int col, int input) {
    const double v0 = v;
    volatile double vt = v0 + srur * std::max(std::abs(v0), typical);
    const double h = vt - v0;
    v = vt;
    if (nx > 0) {
      blk.calc_derivatives(ctx, f1);
      ++block_evals_;
      const auto& q = input < 0 ? L.part(JacobianPart::dxdot_dx()) : L.part(JacobianPart::dxdot_du(input));
      Eigen::Map<Eigen::VectorXd>(vals + q.offset + static_cast<long>(col) * q.rows, nx) = (f1 - f0) / h;
    }
    for (std::size_t k = 0; k < m.ports.size(); ++k) {
      const int p = m.ports[k];
      const auto& q = input < 0 ? L.part(JacobianPart::dy_dx(p)) : L.part(JacobianPart::dy_du(p, input));
      if (q.offset < 0) continue;  // does not read this input directly
      Eigen::Map<Eigen::VectorXd> y1(y1_.data(), q.rows);
      blk.calc_output(p, ctx, y1);
      ++block_evals_;
      Eigen::Map<const Eigen::VectorXd> y0(y0_.data() + m.port_value[k], q.rows);
      Eigen::Map<Eigen::VectorXd>(vals + q.offset + static_cast<long>(col) * q.rows, q.rows) = (y1 - y0) / h;
    }
    v = v0;
  };
  for (int j = 0; j < nx; ++j)
    column(xbuf_[static_cast<std::size_t>(j)], state_scale ? state_scale[x0 + j] : 1.0, j, -1);
  at = 0;
  for (int i = 0; i < blk.num_inputs(); ++i) {
    const int size = blk.input_port(i).size;
    if (m.live_input[static_cast<std::size_t>(i)])
      for (int k = 0; k < size; ++k) column(ubuf_[static_cast<std::size_t>(at + k)], 1.0, k, i);
    at += size;
  }
}

std::vector<int> DiagramJacobian::differenced_blocks() const {
  std::vector<int> out;
  for (const auto& m : members_)
    if (!m.analytic) out.push_back(m.block);
  return out;
}

const JacobianLayout* DiagramJacobian::layout_of(int block) const {
  const int m = member_of_[static_cast<std::size_t>(block)];
  return m < 0 ? nullptr : members_[static_cast<std::size_t>(m)].layout.get();
}

const double* DiagramJacobian::values_of(int block) const {
  const int m = member_of_[static_cast<std::size_t>(block)];
  return m < 0 ? nullptr : vals_.data() + members_[static_cast<std::size_t>(m)].data;
}

}  // namespace blocksim
