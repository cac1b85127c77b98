#include "framework/solve/run_context.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

#include "framework/core/diagnostics.hpp"
#include "framework/core/finite_check.hpp"
#include "framework/solve/jacobian.hpp"
#include "framework/core/params.hpp"

namespace blocksim {

RunContext::RunContext(const CompiledDiagram& d) : d_(d) {
  const std::size_t nb = d_.w_.blocks.size();
  signals_.assign(static_cast<std::size_t>(d_.signal_size_), 0.0);
  logged_row_.assign(static_cast<std::size_t>(d_.logged_width_), 0.0);
  zeros_.assign(static_cast<std::size_t>(d_.max_input_), 0.0);
  modes_.assign(static_cast<std::size_t>(std::max(d_.nmodes_, 1)), 0);
  no_crossing_.assign(static_cast<std::size_t>(std::max(d_.nzc_, 1)), 0);
  events_ = d_.event_kinds_;

  // Input slots point into this run's signal buffer (or at zeros when unconnected).
  std::size_t n_in = 0, n_scratch = 0;
  for (const auto& b : d_.w_.blocks) {
    n_in += static_cast<std::size_t>(b->num_inputs());
    n_scratch += static_cast<std::size_t>(b->num_scratch());
  }
  slots_.reserve(n_in);
  scratch_.reserve(n_scratch);
  scratch_ptrs_.reserve(std::max<std::size_t>(n_scratch, 1));
  std::vector<std::size_t> first_slot(nb), first_scratch(nb);
  std::map<std::string, ScratchBase*> shared;  // declare_shared_scratch: one per key
  for (std::size_t b = 0; b < nb; ++b) {
    const Block& blk = *d_.w_.blocks[b];
    first_slot[b] = slots_.size();
    for (int i = 0; i < blk.num_inputs(); ++i) {
      const int off = d_.in_offset_[b][static_cast<std::size_t>(i)];
      slots_.push_back({off >= 0 ? signals_.data() + off : zeros_.data(), blk.input_port(i).size});
    }
    first_scratch[b] = scratch_ptrs_.size();
    for (int k = 0; k < blk.num_scratch(); ++k) {
      const std::string& key = blk.scratch_key(k);
      if (!key.empty()) {
        if (const auto it = shared.find(key); it != shared.end()) {
          scratch_ptrs_.push_back(it->second);
          continue;
        }
      }
      scratch_.push_back(blk.make_scratch(k));
      scratch_ptrs_.push_back(scratch_.back().get());
      if (!key.empty()) shared.emplace(key, scratch_.back().get());
    }
  }
  ctx_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    const Block& blk = *d_.w_.blocks[b];
    ctx_[b] = Context(0.0, nullptr, blk.num_states(), slots_.data() + static_cast<std::ptrdiff_t>(first_slot[b]),
                      modes_.data() + d_.mode_offset_[b], blk.num_modes(),
                      scratch_ptrs_.data() + static_cast<std::ptrdiff_t>(first_scratch[b]));
  }
  reset();
}

RunContext::~RunContext() = default;

DiagramJacobian& RunContext::jacobian_assembler() {
  if (!jac_) jac_ = std::make_unique<DiagramJacobian>(*this);
  return *jac_;
}

long RunContext::jacobian_block_evals() const { return jac_ ? jac_->block_evals() : 0; }

const SparsePattern& RunContext::jacobian_pattern() { return jacobian_assembler().pattern(); }

int RunContext::jacobian(double t, const double* x, const double* state_scale, double* values) {
  if (stop_.stop_requested()) {
    fault_ = "interrupted by a signal at t = " + fmt_number(t);
    return -1;
  }
  return jacobian_assembler().evaluate(t, x, state_scale, values);
}

void RunContext::reset() {
  for (std::size_t b = 0; b < d_.w_.blocks.size(); ++b) {
    const auto& m0 = d_.w_.blocks[b]->initial_modes();
    for (Eigen::Index i = 0; i < m0.size(); ++i) modes_[static_cast<std::size_t>(d_.mode_offset_[b] + i)] = m0[i];
  }
  rhs_evals_ = 0;
  if (jac_) jac_->reset_counters();
  for (auto& e : events_) e.count = 0;
  seg_end_ = std::numeric_limits<double>::infinity();
  seg_end_left_ = seg_end_;
  fault_.clear();
  for (int b : d_.history_blocks())
    d_.w_.blocks[static_cast<std::size_t>(b)]->reset_history(ctx_[static_cast<std::size_t>(b)]);
}

void RunContext::eval_nodes(const std::vector<Node>& order, double t, const double* x) {
  // One test per evaluation, not per block: a simulation runs the loop without perturbations.
  if (perturb_.empty())
    eval_nodes_impl<false>(order, t, x);
  else
    eval_nodes_impl<true>(order, t, x);
}

template <bool kPerturbed>
void RunContext::eval_nodes_impl(const std::vector<Node>& order, double t, const double* x) {
  // Locals, not members: the blocks' calls below could alias any member as far as the
  // compiler knows, which would make it reload them on every iteration.
  const double tb = block_time(t);
  Context* ctx = ctx_.data();
  const std::size_t nb = ctx_.size();
  const int* x_offset = d_.x_offset_.data();
  for (std::size_t b = 0; b < nb; ++b) {
    ctx[b].set_time(tb);
    ctx[b].set_state(x + x_offset[b]);
  }
  double* signals = signals_.data();
  const BlockPtr* blocks = d_.w_.blocks.data();
  for (const Node& n : order) {
    Eigen::Map<Eigen::VectorXd> y(signals + n.offset, n.size);
    blocks[n.block]->calc_output(n.port, ctx[n.block], y);
    if constexpr (kPerturbed) {
      for (const auto& p : perturb_)
        if (p.offset >= n.offset && p.offset < n.offset + n.size) signals[p.offset] += p.delta;
    }
  }
}

bool RunContext::begin_rhs(double t) {
  ++rhs_evals_;
  if (!stop_.stop_requested()) return true;
  fault_ = "interrupted by a signal at t = " + fmt_number(t);
  return false;
}

int RunContext::rhs(double t, const double* x, double* xdot) {
  if (!begin_rhs(t)) return -1;
  eval_nodes(d_.rhs_order_, t, x);
  return derivatives_and_check(t, xdot);
}

int RunContext::derivatives_from_signals(double t, double* xdot) {
  if (!begin_rhs(t)) return -1;
  return derivatives_and_check(t, xdot);
}

int RunContext::derivatives_and_check(double t, double* xdot) {
  for (int b : d_.rate_blocks_) {
    const auto bb = static_cast<std::size_t>(b);
    Eigen::Map<Eigen::VectorXd> xd(xdot + d_.x_offset_[bb], d_.w_.blocks[bb]->num_states());
    d_.w_.blocks[bb]->calc_derivatives(ctx_[bb], xd);
  }
  for (const auto& [begin, end] : d_.still_spans_) std::fill(xdot + begin, xdot + end, 0.0);
  // Every value the right-hand side wrote checked, no early exit (faults are rare), on the
  // bits: a double is Inf or NaN exactly when its exponent field is all ones, and then,
  // only then, adding one to that field carries into the sign bit. Integer and, add and or
  // vectorize (two values per instruction); it costs half of summing v * 0 with Eigen,
  // whose reduction had a prologue and an epilogue for each short span.
  std::uint64_t carry = nonfinite_carry(xdot, d_.nx_);
  for (const auto& [begin, end] : d_.rhs_spans_) carry |= nonfinite_carry(signals_.data() + begin, end - begin);
  if (!any_nonfinite(carry)) return 0;
  locate_fault(t, xdot, true);
  return 1;
}

int RunContext::roots(double t, const double* x, double* g) {
  eval_nodes(d_.rhs_order_, t, x);
  for (int b : d_.zc_blocks_) {
    const auto bb = static_cast<std::size_t>(b);
    Eigen::Map<Eigen::VectorXd> gb(g + d_.zc_offset_[bb], d_.w_.blocks[bb]->num_zero_crossings());
    d_.w_.blocks[bb]->calc_zero_crossings(ctx_[bb], gb);
  }
  return 0;
}

void RunContext::update_modes(double t, Eigen::Ref<Eigen::VectorXd> x, const int* crossed) {
  if (crossed)
    for (int i = 0; i < d_.nzc_; ++i)
      if (crossed[i] != 0) ++events_[d_.zc_event_index_[static_cast<std::size_t>(i)]].count;
  if (d_.mode_blocks_.empty()) return;
  settle_modes(d_.mode_order_, t, x, crossed);
}

bool RunContext::update_modes_and_outputs(double t, Eigen::Ref<Eigen::VectorXd> x) {
  // The full order holds the mode order's nodes in the same relative order, so the mode
  // blocks see the same inputs, and the last evaluation is every output's.
  if (d_.mode_blocks_.empty())
    eval_nodes(d_.full_order_, t, x.data());
  else
    settle_modes(d_.full_order_, t, x, nullptr);
  return outputs_finite(t);
}

void RunContext::settle_modes(const std::vector<Node>& order, double t, Eigen::Ref<Eigen::VectorXd> x,
                              const int* crossed) {
  // Modes feed each other through signals (a saturation's mode changes the torque a
  // friction mode depends on): iterate to a fixed point.
  constexpr int kMaxPasses = 50;
  bool fresh = false;  // the signals are those of (t, x) and the current modes
  for (int pass = 0; pass < kMaxPasses; ++pass) {
    if (!fresh) eval_nodes(order, t, x.data());
    fresh = true;
    bool changed = false;
    for (int b : d_.mode_blocks_) {
      const auto bb = static_cast<std::size_t>(b);
      const Block& blk = *d_.w_.blocks[bb];
      const int m0 = d_.mode_offset_[bb];
      // One buffer as large as the most modes any block has: resizing it for blocks with
      // different numbers of modes would allocate at every event.
      if (mode_scratch_.size() < d_.nmodes_) mode_scratch_.resize(d_.nmodes_);
      auto ms = mode_scratch_.head(blk.num_modes());
      for (int i = 0; i < blk.num_modes(); ++i) ms[i] = modes_[static_cast<std::size_t>(m0 + i)];
      const int* cr = (crossed && pass == 0) ? crossed + d_.zc_offset_[bb] : no_crossing_.data();
      if (blk.num_zero_crossings() == 0) cr = no_crossing_.data();
      const bool c = blk.update_modes(ctx_[bb], cr, ms, x.segment(d_.x_offset_[bb], blk.num_states()));
      for (int i = 0; i < blk.num_modes(); ++i) modes_[static_cast<std::size_t>(m0 + i)] = ms[i];
      changed = changed || c;
      if (c) eval_nodes(order, t, x.data());
    }
    if (!changed) return;
  }
  throw SimulationError("the modes of the diagram do not settle at t = " + fmt_number(t) + " after " +
                        std::to_string(kMaxPasses) + " passes (blocks switching each other back and forth)");
}

long RunContext::total_events() const {
  long n = 0;
  for (const auto& e : events_) n += e.count;
  return n;
}

void RunContext::step_accepted(double t, const double* x) {
  if (!d_.history_blocks().empty()) record_history(t, x);
}

void RunContext::record_history(double t, const double* x, char* jumped) {
  const auto& blocks = d_.history_blocks();
  if (blocks.empty()) return;
  eval_nodes(d_.full_order_, t, x);
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const auto b = static_cast<std::size_t>(blocks[i]);
    const bool j = d_.w_.blocks[b]->record_history(ctx_[b], t);
    if (jumped) jumped[i] = j ? 1 : 0;
  }
}

bool RunContext::eval_outputs(double t, const double* x) {
  eval_nodes(d_.full_order_, t, x);
  return outputs_finite(t);
}

bool RunContext::outputs_finite(double t) {
  for (const double v : signals_)
    if (!std::isfinite(v)) return !locate_fault(t, nullptr, false);
  return true;
}

bool RunContext::eval_logged(double t, const double* x) {
  eval_nodes(d_.log_order_, t, x);
  // The row gathered here, checked on its bits (finite_check.hpp); copy_logged() copies it.
  const double* const signals = signals_.data();
  const int* const index = d_.logged_index_.data();
  double* const row = logged_row_.data();
  const int n = d_.logged_width_;
  for (int k = 0; k < n; ++k) row[k] = signals[index[k]];
  if (!any_nonfinite(nonfinite_carry(row, n))) return true;
  return !locate_fault(t, nullptr, false);
}

bool RunContext::locate_fault(double t, const double* xdot, bool with_derivatives) {
  auto describe = [](double v) { return std::isnan(v) ? std::string("NaN") : fmt_number(v); };
  const auto& w = d_.w_;
  // Outputs in evaluation order: the first bad one is the origin.
  for (const Node& n : d_.full_order_) {
    for (int i = 0; i < n.size; ++i) {
      const double v = signals_[static_cast<std::size_t>(n.offset + i)];
      if (!std::isfinite(v)) {
        const auto b = static_cast<std::size_t>(n.block);
        fault_ = "block \"" + w.names[b] + "\" (" + w.types[b] + ") output \"" + w.blocks[b]->output_port(n.port).name +
                 "\"[" + std::to_string(i) + "] is " + describe(v) + " at t = " + fmt_number(t);
        return true;
      }
    }
  }
  if (with_derivatives) {
    for (int b : d_.stateful_) {
      const auto bb = static_cast<std::size_t>(b);
      for (int i = 0; i < w.blocks[bb]->num_states(); ++i) {
        const double v = xdot[d_.x_offset_[bb] + i];
        if (!std::isfinite(v)) {
          fault_ = "block \"" + w.names[bb] + "\" (" + w.types[bb] + ") derivative of state " + std::to_string(i) +
                   " is " + describe(v) + " at t = " + fmt_number(t);
          return true;
        }
      }
    }
  }
  return false;
}

Eigen::Map<const Eigen::VectorXd> RunContext::signal(PortId p) const {
  const auto b = static_cast<std::size_t>(p.block);
  return {signals_.data() + d_.out_offset_[b][static_cast<std::size_t>(p.port)],
          d_.w_.blocks[b]->output_port(p.port).size};
}

Eigen::Map<const Eigen::VectorXd> RunContext::signal(const std::string& block, const std::string& port) const {
  return signal(d_.find_output(block, port));
}

void RunContext::set_segment_end(double t_end) {
  seg_end_ = t_end;
  seg_end_left_ = std::nextafter(t_end, -std::numeric_limits<double>::infinity());
}

void RunContext::copy_logged(double* row) const { std::copy(logged_row_.begin(), logged_row_.end(), row); }

}  // namespace blocksim
