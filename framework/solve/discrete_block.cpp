#include "framework/solve/discrete_block.hpp"

#include <cmath>
#include <stdexcept>

#include "framework/core/diagnostics.hpp"

namespace blocksim {

long SampleTime::hit_index(double t) const {
  const double k = std::round((t - offset) / period);
  if (!(std::abs(k) < 9e15)) return LONG_MIN;
  const double tk = offset + k * period;
  // Breakpoints closer than this are merged (CompiledDiagram::breakpoints): the same slack.
  const double slack = 1e-9 * period + 1e-12 * std::max(1.0, std::abs(t));
  return std::abs(t - tk) <= slack ? static_cast<long>(k) : LONG_MIN;
}

std::string SampleTime::describe() const { return "[" + fmt_number(period) + ", " + fmt_number(offset) + "]"; }

SampleTime sample_time_of(const Eigen::VectorXd& v) {
  if (v.size() < 1 || v.size() > 2) reject(v, "must be Ts or [Ts, offset]");
  SampleTime st{v[0], v.size() == 2 ? v[1] : 0.0};
  if (!(st.period > 0) || !std::isfinite(st.period)) reject(v, "period Ts = " + fmt_number(st.period) + " must be > 0");
  if (!(st.offset >= 0 && st.offset < st.period))
    reject(v, "offset " + fmt_number(st.offset) + " must be in [0, Ts) = [0, " + fmt_number(st.period) + ")");
  return st;
}

Eigen::VectorXd sized_initial(const Eigen::VectorXd& initial, const Given<int>& size) {
  if (initial.size() > 1) {
    if (size.given && size.value != initial.size())
      reject(size, std::to_string(size.value) + " disagrees with the " + std::to_string(initial.size()) +
                       " elements of initial");
    return initial;
  }
  return Eigen::VectorXd::Constant(size.value, initial.size() == 1 ? initial[0] : 0.0);
}

ParamSpec sample_time_param() {
  return ParamSpec::vector("sample_time", std::nullopt, "Ts or [Ts, offset] [s]: hits at offset + k Ts").example(0.01);
}

ParamSpec signal_size_param() {
  return ParamSpec::integer("size", 1, "signal size when initial is a number").at_least(1).at_most(1e6);
}

DiscreteBlock::DiscreteBlock(SampleTime st, int nu, int ny, const Eigen::VectorXd& y0, const Eigen::VectorXd& xd0,
                             std::string u_doc, std::string y_doc)
    : DiscreteBlock(st, {{"u", nu, std::move(u_doc)}}, {{"y", ny, std::move(y_doc)}}, y0, xd0) {}

DiscreteBlock::DiscreteBlock(SampleTime st, const std::vector<Port>& inputs, const std::vector<Port>& outputs,
                             const Eigen::VectorXd& y0, const Eigen::VectorXd& xd0)
    : st_(st), hits_(st.offset, st.period), ny_(0), nd_(static_cast<int>(xd0.size())), nu_(0) {
  for (const auto& p : inputs) {
    declare_input(p.name, p.size, p.doc);
    nu_ += p.size;
  }
  for (const auto& p : outputs) {
    declare_output(p.name, p.size, Feedthrough::none(), p.doc);
    y_offset_.push_back(ny_);
    ny_ += p.size;
  }
  held_ = static_cast<int>(outputs.size());
  if (y0.size() != ny_) throw std::logic_error("DiscreteBlock: y0 has the wrong size");
  Eigen::VectorXd x0(ny_ + 2 * nd_);
  x0 << y0, xd0, xd0;
  declare_state(x0);
  declare_modes(Eigen::VectorXi::Constant(1, kNoHit));
  const int changing = ny_ + nd_;
  before_ = declare_scratch([changing] { return Eigen::VectorXd(changing); });
  const int nu = nu_;
  u_all_ = declare_scratch([nu] { return Eigen::VectorXd(nu); });
  declare_sparsity(JacobianPart::dxdot_dx(), {});
  for (int i = 0; i < num_inputs(); ++i) declare_sparsity(JacobianPart::dxdot_du(i), {});
  for (int p = 0; p < held_; ++p) {
    SparsityPattern sel;
    for (int i = 0; i < outputs[static_cast<std::size_t>(p)].size; ++i)
      sel.emplace_back(i, y_offset_[static_cast<std::size_t>(p)] + i);
    declare_sparsity(JacobianPart::dy_dx(p), sel);
  }
}

int DiscreteBlock::declare_derived_output(std::string name, int size, std::string doc) {
  const int p = declare_output(std::move(name), size, Feedthrough::none(), std::move(doc));
  declare_sparsity(JacobianPart::dy_dx(p), {});
  return p;
}

void DiscreteBlock::calc_derived_output(int, const Context&, Eigen::Ref<Eigen::VectorXd>) const {
  throw std::logic_error("DiscreteBlock: a derived output without calc_derived_output");
}

void DiscreteBlock::calc_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  if (port < held_) {
    y = ctx.state().segment(y_offset_[static_cast<std::size_t>(port)], y.size());
    return;
  }
  calc_derived_output(port, ctx, y);
}

void DiscreteBlock::calc_derivatives(const Context&, Eigen::Ref<Eigen::VectorXd> xdot) const { xdot.setZero(); }

void DiscreteBlock::sample_hits(double t0, double t1, std::vector<double>& out) const {
  const double first = std::floor((t0 - st_.offset) / st_.period) + 1;
  const double last = std::ceil((t1 - st_.offset) / st_.period) - 1;
  if (last - first + 1 > static_cast<double>(kMaxHits))
    throw SimulationError("a sample time of " + fmt_number(st_.period) + " s gives " + fmt_number(last - first + 1) +
                          " sample hits between t = " + fmt_number(t0) + " and " + fmt_number(t1) + " (at most " +
                          std::to_string(kMaxHits) + "; each is an integrator restart)");
  for (double k = std::max(first, -9e15); k <= last; ++k) out.push_back(hits_.at(static_cast<long>(k)));
}

bool DiscreteBlock::update_modes(const Context& ctx, const int*, Eigen::Ref<Eigen::VectorXi> modes,
                                 Eigen::Ref<Eigen::VectorXd> x) const {
  const long k = st_.hit_index(ctx.time());
  if (k == LONG_MIN) return false;  // a state event between hits
  // The mode holds the hit index modulo 2^31 (kNoHit before the first): a new hit commits
  // xd_k = the xd_{k+1} of the hit before.
  const int tag = static_cast<int>(k & 0x3fffffff);
  if (modes[0] != tag) {
    x.tail(nd_) = x.segment(ny_, nd_);
    modes[0] = tag;
  }
  auto y = x.head(ny_);
  auto next = x.segment(ny_, nd_);
  Eigen::VectorXd& before = ctx.scratch(before_);
  before = x.head(ny_ + nd_);
  if (num_inputs() == 1) {
    step(ctx, x.tail(nd_), ctx.input(0), next, y);
  } else {
    Eigen::VectorXd& u = ctx.scratch(u_all_);
    for (int i = 0, at = 0; i < num_inputs(); ++i) {
      const auto in = ctx.input(i);
      u.segment(at, in.size()) = in;
      at += static_cast<int>(in.size());
    }
    step(ctx, x.tail(nd_), u, next, y);
  }
  return !(x.head(ny_ + nd_).array() == before.array()).all();
}

void DiscreteBlock::calc_jacobian(const Context&, const BlockJacobian& J) const {
  for (int p = 0; p < held_; ++p) J.values(JacobianPart::dy_dx(p)).setOnes();
}

}  // namespace blocksim
