#include "framework/discrete_block.hpp"

#include <cmath>

#include "framework/diagnostics.hpp"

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
  return ParamSpec::vector("sample_time", std::nullopt, "Ts or [Ts, offset] [s]: hits at offset + k Ts");
}

ParamSpec signal_size_param() {
  return ParamSpec::integer("size", 1, "signal size when initial is a number").at_least(1).at_most(1e6);
}

DiscreteBlock::DiscreteBlock(SampleTime st, int nu, int ny, const Eigen::VectorXd& y0, const Eigen::VectorXd& xd0,
                             std::string u_doc, std::string y_doc)
    : st_(st), hits_(st.offset, st.period), ny_(ny), nd_(static_cast<int>(xd0.size())) {
  u_ = declare_input("u", nu, std::move(u_doc));
  declare_output("y", ny, Feedthrough::none(), std::move(y_doc));
  Eigen::VectorXd x0(ny_ + 2 * nd_);
  x0 << y0, xd0, xd0;
  declare_state(x0);
  declare_modes(Eigen::VectorXi::Constant(1, kNoHit));
  const int changing = ny_ + nd_;
  before_ = declare_scratch([changing] { return Eigen::VectorXd(changing); });
  declare_sparsity(JacobianPart::dxdot_dx(), {});
  declare_sparsity(JacobianPart::dxdot_du(u_), {});
  SparsityPattern sel;
  for (int i = 0; i < ny_; ++i) sel.emplace_back(i, i);
  declare_sparsity(JacobianPart::dy_dx(0), sel);
}

void DiscreteBlock::calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  y = ctx.state().head(ny_);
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
  step(x.tail(nd_), ctx.input(u_), next, y);
  return !(x.head(ny_ + nd_).array() == before.array()).all();
}

void DiscreteBlock::calc_jacobian(const Context&, const BlockJacobian& J) const {
  J.values(JacobianPart::dy_dx(0)).setOnes();
}

}  // namespace blocksim
