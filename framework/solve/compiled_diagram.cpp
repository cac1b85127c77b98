#include "framework/solve/compiled_diagram.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace blocksim {

namespace {
// [begin, end) spans sorted, overlapping and touching ones joined.
std::vector<std::pair<int, int>> merged_spans(std::vector<std::pair<int, int>> spans) {
  std::sort(spans.begin(), spans.end());
  std::vector<std::pair<int, int>> out;
  for (const auto& sp : spans) {
    if (!out.empty() && sp.first <= out.back().second)
      out.back().second = std::max(out.back().second, sp.second);
    else
      out.push_back(sp);
  }
  return out;
}
}  // namespace

namespace {

// Output ports as graph nodes: node id = first_node[b] + port.
struct PortGraph {
  std::vector<int> first_node;
  std::vector<PortId> nodes;
  std::vector<std::vector<int>> deps;  // deps[n]: nodes that n reads directly

  explicit PortGraph(const Wiring& w) {
    for (std::size_t b = 0; b < w.blocks.size(); ++b) {
      first_node.push_back(static_cast<int>(nodes.size()));
      for (int o = 0; o < w.blocks[b]->num_outputs(); ++o) nodes.push_back({static_cast<int>(b), o});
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
            auto it = std::find_if(stack.begin(), stack.end(), [d](const auto& e) { return e.first == d; });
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

CompiledDiagram::CompiledDiagram(std::string name, Wiring wiring, const std::vector<PortId>& logs,
                                 const std::vector<int>& every)
    : name_(std::move(name)), w_(std::move(wiring)) {
  const std::size_t nb = w_.blocks.size();
  if (w_.names.size() != nb || w_.sources.size() != nb || w_.types.size() != nb)
    throw std::logic_error("CompiledDiagram: inconsistent wiring");
  lay_out_states();
  lay_out_modes();
  lay_out_signals();
  for (std::size_t b = 0; b < nb; ++b) {
    if (w_.blocks[b]->records_history()) history_blocks_.push_back(static_cast<int>(b));
    if (const double d = w_.blocks[b]->history_step_limit(); d > 0)
      min_delay_ = min_delay_ > 0 ? std::min(min_delay_, d) : d;
  }

  // Schedules.
  PortGraph g(w_);
  std::vector<int> order, cycle;
  if (!g.order(order, cycle)) throw std::logic_error("CompiledDiagram: algebraic loop survived validation");
  auto node_of = [&](int n) {
    const PortId p = g.nodes[static_cast<std::size_t>(n)];
    const Block& blk = *w_.blocks[static_cast<std::size_t>(p.block)];
    return Node{p.block, p.port, out_offset_[static_cast<std::size_t>(p.block)][static_cast<std::size_t>(p.port)],
                blk.output_port(p.port).size};
  };
  std::vector<int> work;
  // The inputs of `blocks`, as schedule nodes.
  auto inputs_of = [&](const std::vector<int>& blocks, std::vector<int>& out) {
    for (int b : blocks) {
      const Block& blk = *w_.blocks[static_cast<std::size_t>(b)];
      for (int i = 0; i < blk.num_inputs(); ++i) {
        const PortId src = w_.sources[static_cast<std::size_t>(b)][static_cast<std::size_t>(i)];
        if (src.valid()) out.push_back(g.first_node[static_cast<std::size_t>(src.block)] + src.port);
      }
    }
  };
  std::vector<int> readers;  // blocks whose inputs the RHS and roots need
  for (int b : stateful_)
    if (w_.blocks[static_cast<std::size_t>(b)]->derivatives_read_inputs()) readers.push_back(b);
  readers.insert(readers.end(), zc_blocks_.begin(), zc_blocks_.end());
  inputs_of(readers, work);
  const std::vector<char> needed = g.closure(work);
  inputs_of(mode_blocks_, work);  // and the mode updates
  const std::vector<char> for_modes = g.closure(work);
  for (int n : order) {
    full_order_.push_back(node_of(n));
    if (needed[static_cast<std::size_t>(n)]) rhs_order_.push_back(node_of(n));
    if (for_modes[static_cast<std::size_t>(n)]) mode_order_.push_back(node_of(n));
  }
  for (const Node& n : rhs_order_) rhs_spans_.emplace_back(n.offset, n.offset + n.size);
  rhs_spans_ = merged_spans(std::move(rhs_spans_));
  still_spans_ = merged_spans(std::move(still_spans_));

  // Logged signals.
  std::vector<PortId> log = logs;
  if (log.empty())
    for (std::size_t b = 0; b < nb; ++b)
      for (int o = 0; o < w_.blocks[b]->num_outputs(); ++o) log.push_back({static_cast<int>(b), o});
  work.clear();
  for (std::size_t i = 0; i < log.size(); ++i) {
    const PortId& p = log[i];
    const auto b = static_cast<std::size_t>(p.block);
    const auto& port = w_.blocks[b]->output_port(p.port);
    const std::size_t ei = logs.empty() ? 0 : i;
    // A port named "law.u" is a sampled subsystem's inner signal: logged as "controller/law.u".
    const char sep = port.name.find('.') == std::string::npos ? '.' : '/';
    logged_.push_back({w_.names[b] + sep + port.name, out_offset_[b][static_cast<std::size_t>(p.port)], port.size,
                       ei < every.size() ? std::max(1, every[ei]) : 1});
    logged_width_ += port.size;
    for (int k = 0; k < port.size; ++k) logged_index_.push_back(out_offset_[b][static_cast<std::size_t>(p.port)] + k);
    work.push_back(g.first_node[b] + p.port);
  }
  const std::vector<char> for_log = g.closure(work);
  for (int n : order)
    if (for_log[static_cast<std::size_t>(n)]) log_order_.push_back(node_of(n));
}

// State slices.
void CompiledDiagram::lay_out_states() {
  const std::size_t nb = w_.blocks.size();
  x_offset_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    x_offset_[b] = nx_;
    nx_ += w_.blocks[b]->num_states();
    if (w_.blocks[b]->num_states() > 0) {
      stateful_.push_back(static_cast<int>(b));
      if (!w_.blocks[b]->derivatives_are_zero())
        rate_blocks_.push_back(static_cast<int>(b));
      else
        still_spans_.emplace_back(x_offset_[b], x_offset_[b] + w_.blocks[b]->num_states());
    }
  }
}

// Modes and zero crossings.
void CompiledDiagram::lay_out_modes() {
  const std::size_t nb = w_.blocks.size();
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
      zc_event_index_.push_back(event_kinds_.size());
      event_kinds_.push_back({w_.names[b], blk.zero_crossing_name(i), 0});
    }
  }
}

// Signal slots: one per output port; each input reads the slot of its driver.
void CompiledDiagram::lay_out_signals() {
  const std::size_t nb = w_.blocks.size();
  out_offset_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const Block& blk = *w_.blocks[b];
    for (int o = 0; o < blk.num_outputs(); ++o) {
      out_offset_[b].push_back(signal_size_);
      signal_size_ += blk.output_port(o).size;
    }
    for (int i = 0; i < blk.num_inputs(); ++i) max_input_ = std::max(max_input_, blk.input_port(i).size);
  }
  in_offset_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const Block& blk = *w_.blocks[b];
    for (int i = 0; i < blk.num_inputs(); ++i) {
      const PortId src = w_.sources[b][static_cast<std::size_t>(i)];
      if (src.valid()) {
        const auto sb = static_cast<std::size_t>(src.block);
        if (w_.blocks[sb]->output_port(src.port).size != blk.input_port(i).size)
          throw std::logic_error("CompiledDiagram: size mismatch survived validation");
        in_offset_[b].push_back(out_offset_[sb][static_cast<std::size_t>(src.port)]);
      } else {
        if (!blk.input_port(i).optional)
          throw std::logic_error("CompiledDiagram: unconnected input survived validation");
        in_offset_[b].push_back(-1);
      }
    }
  }
}

int CompiledDiagram::find_block(const std::string& name) const {
  for (std::size_t b = 0; b < w_.names.size(); ++b)
    if (w_.names[b] == name) return static_cast<int>(b);
  return -1;
}

PortId CompiledDiagram::find_output(const std::string& block, const std::string& port) const {
  const int b = find_block(block);
  if (b < 0) throw std::invalid_argument("no block named \"" + block + "\"");
  const int p = w_.blocks[static_cast<std::size_t>(b)]->find_output(port);
  if (p < 0) throw std::invalid_argument("block \"" + block + "\" has no output \"" + port + "\"");
  return {b, p};
}

void CompiledDiagram::initial_state(Eigen::Ref<Eigen::VectorXd> x0) const {
  for (std::size_t b = 0; b < w_.blocks.size(); ++b) {
    const int n = w_.blocks[b]->num_states();
    if (n > 0) x0.segment(x_offset_[b], n) = w_.blocks[b]->initial_state();
  }
}

const std::string& CompiledDiagram::zero_crossing_block(int i) const {
  return event_kinds_[zc_event_index_[static_cast<std::size_t>(i)]].block;
}

std::string CompiledDiagram::describe_state(int i) const {
  for (std::size_t b = 0; b < w_.blocks.size(); ++b) {
    const int n = w_.blocks[b]->num_states();
    if (i >= x_offset_[b] && i < x_offset_[b] + n)
      return "block \"" + w_.names[b] + "\" (" + w_.types[b] + ") state " + std::to_string(i - x_offset_[b]);
  }
  return "state " + std::to_string(i);
}

std::vector<double> CompiledDiagram::breakpoints(double t0, double t1, std::vector<char>* sample_only) const {
  std::vector<double> out, hits;
  for (const auto& b : w_.blocks) {
    b->time_breakpoints(t0, t1, out);
    b->sample_hits(t0, t1, hits);
  }
  // (t, 1 for a sample hit), sorted by time, events before hits at the same instant.
  std::vector<std::pair<double, char>> all;
  all.reserve(out.size() + hits.size());
  for (double t : out) all.emplace_back(t, 0);
  for (double t : hits) all.emplace_back(t, 1);
  std::sort(all.begin(), all.end());
  // Instants within breakpoint_tolerance are one breakpoint; one that close to t0 or t1 is
  // no breakpoint of this span at all.
  const auto tol = breakpoint_tolerance;
  std::vector<double> merged;
  if (sample_only) sample_only->clear();
  for (const auto& [t, hit] : all) {
    if (!(t - t0 > tol(t) && t1 - t > tol(t))) continue;
    if (!merged.empty() && t - merged.back() <= tol(t)) {
      if (sample_only && !hit) sample_only->back() = 0;
      continue;
    }
    merged.push_back(t);
    if (sample_only) sample_only->push_back(hit);
  }
  return merged;
}

bool CompiledDiagram::sample_hit_at(double t) const {
  const double tol = breakpoint_tolerance(t);
  std::vector<double> hits;
  for (const auto& b : w_.blocks) {
    b->sample_hits(t - tol, t + tol, hits);
    if (!hits.empty()) return true;
  }
  return false;
}

bool CompiledDiagram::breakpoint_at(double t) const {
  if (sample_hit_at(t)) return true;
  const double w = 1e-9 * std::max(1.0, std::abs(t));  // wide enough that breakpoints() keeps t
  for (double b : breakpoints(t - w, t + w))
    if (std::abs(b - t) <= breakpoint_tolerance(t)) return true;
  return false;
}

std::vector<std::string> CompiledDiagram::logged_columns() const {
  std::vector<std::string> cols;
  for (const auto& s : logged_)
    for (int i = 0; i < s.size; ++i) cols.push_back(s.name + "[" + std::to_string(i) + "]");
  return cols;
}

}  // namespace blocksim
