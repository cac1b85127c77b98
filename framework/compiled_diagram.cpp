#include "framework/compiled_diagram.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "framework/params.hpp"

namespace blocksim {

namespace {

// Output ports as graph nodes: node id = first_node[b] + port.
struct PortGraph {
  std::vector<int> first_node;
  std::vector<PortId> nodes;
  std::vector<std::vector<int>> deps;  // deps[n]: nodes that n reads directly

  explicit PortGraph(const Wiring& w) {
    for (std::size_t b = 0; b < w.blocks.size(); ++b) {
      first_node.push_back(static_cast<int>(nodes.size()));
      for (int o = 0; o < w.blocks[b]->num_outputs(); ++o)
        nodes.push_back({static_cast<int>(b), o});
    }
    deps.resize(nodes.size());
    for (std::size_t n = 0; n < nodes.size(); ++n) {
      const auto [b, o] = nodes[n];
      const Block& blk = *w.blocks[static_cast<std::size_t>(b)];
      for (int i : blk.output_port(o).feedthrough) {
        const PortId src = w.sources[static_cast<std::size_t>(b)][static_cast<std::size_t>(i)];
        if (src.valid()) deps[n].push_back(first_node[static_cast<std::size_t>(src.block)] + src.port);
      }
    }
  }

  // The nodes `seeds` read, directly or through other outputs, the seeds included.
  std::vector<char> closure(std::vector<int> seeds) const {
    std::vector<char> in(nodes.size(), 0);
    while (!seeds.empty()) {
      const int n = seeds.back();
      seeds.pop_back();
      if (in[static_cast<std::size_t>(n)]) continue;
      in[static_cast<std::size_t>(n)] = 1;
      for (int d : deps[static_cast<std::size_t>(n)]) seeds.push_back(d);
    }
    return in;
  }

  // Depth-first topological order; on a cycle, fills `cycle` and returns false.
  bool order(std::vector<int>& out, std::vector<int>& cycle) const {
    enum : char { kNew, kActive, kDone };
    std::vector<char> state(nodes.size(), kNew);
    std::vector<std::pair<int, std::size_t>> stack;  // node, next dependency
    for (std::size_t root = 0; root < nodes.size(); ++root) {
      if (state[root] != kNew) continue;
      stack.push_back({static_cast<int>(root), 0});
      state[root] = kActive;
      while (!stack.empty()) {
        auto& [n, next] = stack.back();
        if (next < deps[static_cast<std::size_t>(n)].size()) {
          const int d = deps[static_cast<std::size_t>(n)][next++];
          if (state[static_cast<std::size_t>(d)] == kActive) {
            // The cycle runs from d's place on the stack to the top.
            auto it = std::find_if(stack.begin(), stack.end(),
                                   [d](const auto& e) { return e.first == d; });
            for (; it != stack.end(); ++it) cycle.push_back(it->first);
            return false;
          }
          if (state[static_cast<std::size_t>(d)] == kNew) {
            state[static_cast<std::size_t>(d)] = kActive;
            stack.push_back({d, 0});
          }
        } else {
          state[static_cast<std::size_t>(n)] = kDone;
          out.push_back(n);
          stack.pop_back();
        }
      }
    }
    return true;
  }
};

}  // namespace

std::vector<PortId> find_algebraic_loop(const Wiring& w) {
  PortGraph g(w);
  std::vector<int> order, cycle;
  if (g.order(order, cycle)) return {};
  // The stack holds readers before what they read; print in data-flow order.
  std::reverse(cycle.begin(), cycle.end());
  std::vector<PortId> out;
  for (int n : cycle) out.push_back(g.nodes[static_cast<std::size_t>(n)]);
  return out;
}

CompiledDiagram::CompiledDiagram(std::string name, Wiring wiring, const std::vector<PortId>& logs)
    : name_(std::move(name)), w_(std::move(wiring)) {
  const std::size_t nb = w_.blocks.size();
  if (w_.names.size() != nb || w_.sources.size() != nb || w_.types.size() != nb)
    throw std::logic_error("CompiledDiagram: inconsistent wiring");
  seg_end_ = std::numeric_limits<double>::infinity();
  seg_end_left_ = seg_end_;

  // State slices.
  x_offset_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    x_offset_[b] = nx_;
    nx_ += w_.blocks[b]->num_states();
    if (w_.blocks[b]->num_states() > 0) stateful_.push_back(static_cast<int>(b));
  }

  // Modes and zero crossings.
  zc_offset_.resize(nb);
  mode_offset_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const Block& blk = *w_.blocks[b];
    zc_offset_[b] = nzc_;
    mode_offset_[b] = nmodes_;
    nzc_ += blk.num_zero_crossings();
    nmodes_ += blk.num_modes();
    if (blk.num_zero_crossings() > 0) zc_blocks_.push_back(static_cast<int>(b));
    if (blk.num_modes() > 0) mode_blocks_.push_back(static_cast<int>(b));
    for (int i = 0; i < blk.num_zero_crossings(); ++i) {
      zc_event_index_.push_back(events_.size());
      events_.push_back({w_.names[b], blk.zero_crossing_name(i), 0});
    }
  }
  modes_.assign(static_cast<std::size_t>(std::max(nmodes_, 1)), 0);
  no_crossing_.assign(static_cast<std::size_t>(std::max(nzc_, 1)), 0);
  reset_modes();

  // Signal slots: one per output port.
  int total = 0, max_in = 0, n_in = 0;
  out_offset_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const Block& blk = *w_.blocks[b];
    for (int o = 0; o < blk.num_outputs(); ++o) {
      out_offset_[b].push_back(total);
      total += blk.output_port(o).size;
    }
    for (int i = 0; i < blk.num_inputs(); ++i) max_in = std::max(max_in, blk.input_port(i).size);
    n_in += blk.num_inputs();
  }
  signals_.assign(static_cast<std::size_t>(total), 0.0);
  zeros_.assign(static_cast<std::size_t>(std::max(max_in, 1)), 0.0);

  // Input slots point at the driving output's slot (or at zeros when unconnected).
  slots_.reserve(static_cast<std::size_t>(n_in));
  ctx_.resize(nb);
  std::vector<std::size_t> first_slot(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const Block& blk = *w_.blocks[b];
    first_slot[b] = slots_.size();
    for (int i = 0; i < blk.num_inputs(); ++i) {
      const PortId src = w_.sources[b][static_cast<std::size_t>(i)];
      InputSlot s;
      s.size = blk.input_port(i).size;
      if (src.valid()) {
        const auto sb = static_cast<std::size_t>(src.block);
        if (w_.blocks[sb]->output_port(src.port).size != s.size)
          throw std::logic_error("CompiledDiagram: size mismatch survived validation");
        s.data = signals_.data() + out_offset_[sb][static_cast<std::size_t>(src.port)];
      } else {
        if (!blk.input_port(i).optional)
          throw std::logic_error("CompiledDiagram: unconnected input survived validation");
        s.data = zeros_.data();
      }
      slots_.push_back(s);
    }
  }
  for (std::size_t b = 0; b < nb; ++b)
    ctx_[b] = Context(0.0, nullptr, w_.blocks[b]->num_states(),
                      slots_.data() + static_cast<std::ptrdiff_t>(first_slot[b]),
                      modes_.data() + mode_offset_[b], w_.blocks[b]->num_modes());

  // Schedules.
  PortGraph g(w_);
  std::vector<int> order, cycle;
  if (!g.order(order, cycle))
    throw std::logic_error("CompiledDiagram: algebraic loop survived validation");
  auto node_of = [&](int n) {
    const PortId p = g.nodes[static_cast<std::size_t>(n)];
    return Node{p.block, p.port,
                out_offset_[static_cast<std::size_t>(p.block)][static_cast<std::size_t>(p.port)],
                w_.blocks[static_cast<std::size_t>(p.block)]->output_port(p.port).size};
  };
  std::vector<int> work;
  std::vector<int> readers = stateful_;  // blocks whose inputs the RHS and roots need
  readers.insert(readers.end(), zc_blocks_.begin(), zc_blocks_.end());
  for (int b : readers) {
    const Block& blk = *w_.blocks[static_cast<std::size_t>(b)];
    for (int i = 0; i < blk.num_inputs(); ++i) {
      const PortId src = w_.sources[static_cast<std::size_t>(b)][static_cast<std::size_t>(i)];
      if (src.valid()) work.push_back(g.first_node[static_cast<std::size_t>(src.block)] + src.port);
    }
  }
  const std::vector<char> needed = g.closure(work);
  for (int n : order) {
    full_order_.push_back(node_of(n));
    if (needed[static_cast<std::size_t>(n)]) rhs_order_.push_back(node_of(n));
  }

  // Logged signals.
  std::vector<PortId> log = logs;
  if (log.empty())
    for (std::size_t b = 0; b < nb; ++b)
      for (int o = 0; o < w_.blocks[b]->num_outputs(); ++o) log.push_back({static_cast<int>(b), o});
  work.clear();
  for (const PortId& p : log) {
    const auto b = static_cast<std::size_t>(p.block);
    const auto& port = w_.blocks[b]->output_port(p.port);
    logged_.push_back({w_.names[b] + "." + port.name,
                       out_offset_[b][static_cast<std::size_t>(p.port)], port.size});
    logged_width_ += port.size;
    work.push_back(g.first_node[b] + p.port);
  }
  const std::vector<char> for_log = g.closure(work);
  for (int n : order)
    if (for_log[static_cast<std::size_t>(n)]) log_order_.push_back(node_of(n));
}

int CompiledDiagram::find_block(const std::string& name) const {
  for (std::size_t b = 0; b < w_.names.size(); ++b)
    if (w_.names[b] == name) return static_cast<int>(b);
  return -1;
}

void CompiledDiagram::initial_state(Eigen::Ref<Eigen::VectorXd> x0) const {
  for (std::size_t b = 0; b < w_.blocks.size(); ++b) {
    const int n = w_.blocks[b]->num_states();
    if (n > 0) x0.segment(x_offset_[b], n) = w_.blocks[b]->initial_state();
  }
}

void CompiledDiagram::eval_nodes(const std::vector<Node>& order, double t, const double* x) {
  const double tb = block_time(t);
  for (std::size_t b = 0; b < ctx_.size(); ++b) {
    ctx_[b].set_time(tb);
    ctx_[b].set_state(x + x_offset_[b]);
  }
  for (const Node& n : order) {
    Eigen::Map<Eigen::VectorXd> y(signals_.data() + n.offset, n.size);
    w_.blocks[static_cast<std::size_t>(n.block)]->calc_output(
        n.port, ctx_[static_cast<std::size_t>(n.block)], y);
  }
}

int CompiledDiagram::rhs(double t, const double* x, double* xdot) {
  ++rhs_evals_;
  eval_nodes(rhs_order_, t, x);
  for (int b : stateful_) {
    const auto bb = static_cast<std::size_t>(b);
    Eigen::Map<Eigen::VectorXd> xd(xdot + x_offset_[bb], w_.blocks[bb]->num_states());
    w_.blocks[bb]->calc_derivatives(ctx_[bb], xd);
  }
  bool finite = true;
  for (const double v : signals_) finite = finite && std::isfinite(v);
  for (int i = 0; i < nx_; ++i) finite = finite && std::isfinite(xdot[i]);
  if (finite) return 0;
  locate_fault(t, xdot, true);
  return 1;
}

void CompiledDiagram::reset_counters() {
  rhs_evals_ = 0;
  for (auto& e : events_) e.count = 0;
}

void CompiledDiagram::reset_modes() {
  for (std::size_t b = 0; b < w_.blocks.size(); ++b) {
    const auto& m0 = w_.blocks[b]->initial_modes();
    for (Eigen::Index i = 0; i < m0.size(); ++i) modes_[static_cast<std::size_t>(mode_offset_[b] + i)] = m0[i];
  }
}

int CompiledDiagram::roots(double t, const double* x, double* g) {
  eval_nodes(rhs_order_, t, x);
  for (int b : zc_blocks_) {
    const auto bb = static_cast<std::size_t>(b);
    Eigen::Map<Eigen::VectorXd> gb(g + zc_offset_[bb], w_.blocks[bb]->num_zero_crossings());
    w_.blocks[bb]->calc_zero_crossings(ctx_[bb], gb);
  }
  return 0;
}

void CompiledDiagram::update_modes(double t, Eigen::Ref<Eigen::VectorXd> x, const int* crossed) {
  if (crossed)
    for (int i = 0; i < nzc_; ++i)
      if (crossed[i] != 0) ++events_[zc_event_index_[static_cast<std::size_t>(i)]].count;
  if (mode_blocks_.empty()) return;
  // Modes feed each other through signals (a saturation's mode changes the torque a
  // friction mode depends on): iterate to a fixed point.
  constexpr int kMaxPasses = 50;
  for (int pass = 0; pass < kMaxPasses; ++pass) {
    eval_nodes(full_order_, t, x.data());
    bool changed = false;
    for (int b : mode_blocks_) {
      const auto bb = static_cast<std::size_t>(b);
      const Block& blk = *w_.blocks[bb];
      mode_scratch_.resize(blk.num_modes());
      for (int i = 0; i < blk.num_modes(); ++i) mode_scratch_[i] = modes_[static_cast<std::size_t>(mode_offset_[bb] + i)];
      const int* cr = (crossed && pass == 0) ? crossed + zc_offset_[bb] : no_crossing_.data();
      if (blk.num_zero_crossings() == 0) cr = no_crossing_.data();
      const bool c = blk.update_modes(ctx_[bb], cr, mode_scratch_, x.segment(x_offset_[bb], blk.num_states()));
      for (int i = 0; i < blk.num_modes(); ++i) modes_[static_cast<std::size_t>(mode_offset_[bb] + i)] = mode_scratch_[i];
      changed = changed || c;
      if (c) eval_nodes(full_order_, t, x.data());
    }
    if (!changed) return;
  }
  throw SimulationError("the modes of the diagram do not settle at t = " + fmt_number(t) + " after " +
                        std::to_string(kMaxPasses) + " passes (blocks switching each other back and forth)");
}

long CompiledDiagram::total_events() const {
  long n = 0;
  for (const auto& e : events_) n += e.count;
  return n;
}

const std::string& CompiledDiagram::zero_crossing_block(int i) const {
  return events_[zc_event_index_[static_cast<std::size_t>(i)]].block;
}

std::string CompiledDiagram::describe_state(int i) const {
  for (std::size_t b = 0; b < w_.blocks.size(); ++b) {
    const int n = w_.blocks[b]->num_states();
    if (i >= x_offset_[b] && i < x_offset_[b] + n)
      return "block \"" + w_.names[b] + "\" (" + w_.types[b] + ") state " +
             std::to_string(i - x_offset_[b]);
  }
  return "state " + std::to_string(i);
}

bool CompiledDiagram::eval_outputs(double t, const double* x) {
  eval_nodes(full_order_, t, x);
  for (const double v : signals_)
    if (!std::isfinite(v)) return !locate_fault(t, nullptr, false);
  return true;
}

bool CompiledDiagram::eval_logged(double t, const double* x) {
  eval_nodes(log_order_, t, x);
  for (const auto& s : logged_)
    for (int i = 0; i < s.size; ++i)
      if (!std::isfinite(signals_[static_cast<std::size_t>(s.offset + i)])) return !locate_fault(t, nullptr, false);
  return true;
}

bool CompiledDiagram::locate_fault(double t, const double* xdot, bool with_derivatives) {
  auto describe = [](double v) { return std::isnan(v) ? std::string("NaN") : fmt_number(v); };
  // Outputs in evaluation order: the first bad one is the origin.
  for (const Node& n : full_order_) {
    for (int i = 0; i < n.size; ++i) {
      const double v = signals_[static_cast<std::size_t>(n.offset + i)];
      if (!std::isfinite(v)) {
        const auto b = static_cast<std::size_t>(n.block);
        fault_ = "block \"" + w_.names[b] + "\" (" + w_.types[b] + ") output \"" +
                 w_.blocks[b]->output_port(n.port).name + "\"[" + std::to_string(i) + "] is " +
                 describe(v) + " at t = " + fmt_number(t);
        return true;
      }
    }
  }
  if (with_derivatives) {
    for (int b : stateful_) {
      const auto bb = static_cast<std::size_t>(b);
      for (int i = 0; i < w_.blocks[bb]->num_states(); ++i) {
        const double v = xdot[x_offset_[bb] + i];
        if (!std::isfinite(v)) {
          fault_ = "block \"" + w_.names[bb] + "\" (" + w_.types[bb] + ") derivative of state " +
                   std::to_string(i) + " is " + describe(v) + " at t = " + fmt_number(t);
          return true;
        }
      }
    }
  }
  return false;
}

Eigen::Map<const Eigen::VectorXd> CompiledDiagram::signal(PortId p) const {
  const auto b = static_cast<std::size_t>(p.block);
  return {signals_.data() + out_offset_[b][static_cast<std::size_t>(p.port)],
          w_.blocks[b]->output_port(p.port).size};
}

Eigen::Map<const Eigen::VectorXd> CompiledDiagram::signal(const std::string& block,
                                                          const std::string& port) const {
  const int b = find_block(block);
  if (b < 0) throw std::invalid_argument("no block named \"" + block + "\"");
  const int p = w_.blocks[static_cast<std::size_t>(b)]->find_output(port);
  if (p < 0) throw std::invalid_argument("block \"" + block + "\" has no output \"" + port + "\"");
  return signal(PortId{b, p});
}

std::vector<double> CompiledDiagram::breakpoints(double t0, double t1) const {
  std::vector<double> out;
  for (const auto& b : w_.blocks) b->time_breakpoints(t0, t1, out);
  std::erase_if(out, [&](double t) { return !(t > t0 && t < t1); });
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

void CompiledDiagram::set_segment_end(double t_end) {
  seg_end_ = t_end;
  seg_end_left_ = std::nextafter(t_end, -std::numeric_limits<double>::infinity());
}

std::vector<std::string> CompiledDiagram::logged_columns() const {
  std::vector<std::string> cols;
  for (const auto& s : logged_)
    for (int i = 0; i < s.size; ++i) cols.push_back(s.name + "[" + std::to_string(i) + "]");
  return cols;
}

void CompiledDiagram::copy_logged(double* row) const {
  for (const auto& s : logged_)
    for (int i = 0; i < s.size; ++i) *row++ = signals_[static_cast<std::size_t>(s.offset + i)];
}

}  // namespace blocksim
