#include "framework/solve/sampled_subsystem.hpp"

#include <algorithm>
#include <stdexcept>

#include <unsupported/Eigen/MatrixFunctions>

#include "framework/solve/run_context.hpp"
#include "framework/solve/settings.hpp"

namespace blocksim {

namespace {
// A sampled input inside the subsystem: its value is its state, set at each hit and
// constant over the period (zero derivative).
class Inport final : public Block {
 public:
  explicit Inport(int n) {
    declare_output("y", n, Feedthrough::none(), "the input sampled at the last hit");
    declare_state(Eigen::VectorXd::Zero(n));
    declare_sparsity(JacobianPart::dxdot_dx(), {});
    declare_sparsity(JacobianPart::dy_dx(0), diagonal_pattern(n));
  }
  void calc_output(int, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const override { y = ctx.state(); }
  void calc_derivatives(const Context&, Eigen::Ref<Eigen::VectorXd> xdot) const override { xdot.setZero(); }
  bool derivatives_are_zero() const override { return true; }
  bool has_jacobian() const override { return true; }
  void calc_jacobian(const Context&, const BlockJacobian& J) const override {
    J.values(JacobianPart::dy_dx(0)).setOnes();
  }
};

Eigen::VectorXd initial_state_of(const CompiledDiagram& d) {
  Eigen::VectorXd x(d.size());
  d.initial_state(x);
  return x;
}
}  // namespace

// One run's memory: the inner diagram's run context and the stages of a step. A step is
// a pure function of (t_k, xd_k, u_k), so the last one is remembered: the engine calls
// the block again at the same hit until nothing changes, and the second call costs a
// comparison instead of a step.
struct SampledSubsystem::Work {
  explicit Work(const CompiledDiagram& d)
      : ctx(d), x(d.size()), stage(d.size()), k1(d.size()), k2(d.size()), k3(d.size()), k4(d.size()) {}
  RunContext ctx;
  Eigen::VectorXd x, stage, k1, k2, k3, k4;
  // "exact": the inner Jacobian M (with the inports' columns: [[A, B], [0, 0]]) and
  // e^(M Ts), computed at the first hit.
  bool have_phi = false;
  Eigen::MatrixXd M, phi;
  // The last step: its arguments and results.
  bool have_last = false;
  double last_t = 0.0;
  Eigen::VectorXd last_xd, last_u, last_next, last_y;
  // The last derived-output evaluation: the inner state it was made at, and its time.
  bool have_derived = false;
  double derived_t = 0.0;
  Eigen::VectorXd derived_x;
};

bool SampledSubsystem::parse_method(const std::string& name, Method& m) {
  if (name == "euler")
    m = Method::euler;
  else if (name == "rk4")
    m = Method::rk4;
  else if (name == "exact")
    m = Method::exact;
  else
    return false;
  return true;
}

const char* SampledSubsystem::method_name(Method m) {
  return m == Method::euler ? "euler" : (m == Method::rk4 ? "rk4" : "exact");
}

BlockPtr SampledSubsystem::make_inport(int size) { return BlockPtr(new Inport(size)); }

std::vector<DiscreteBlock::Port> SampledSubsystem::input_ports(const std::vector<Input>& in) {
  std::vector<Port> p;
  for (const auto& i : in) p.push_back({i.name, i.size, "sampled at each hit"});
  return p;
}

std::vector<DiscreteBlock::Port> SampledSubsystem::output_ports(const CompiledDiagram& inner,
                                                                const std::vector<Output>& out) {
  std::vector<Port> p;
  for (const auto& o : out)
    p.push_back({o.name, inner.block(o.inner.block).output_port(o.inner.port).size, "held between hits"});
  return p;
}

int SampledSubsystem::held_size(const CompiledDiagram& inner, const std::vector<Output>& out) {
  int n = 0;
  for (const auto& o : out) n += inner.block(o.inner.block).output_port(o.inner.port).size;
  return n;
}

SampledSubsystem::SampledSubsystem(SampleTime st, Method method, int substeps, std::unique_ptr<CompiledDiagram> inner,
                                   std::vector<Input> inputs, std::vector<Output> outputs, std::vector<Output> derived)
    : DiscreteBlock(st, input_ports(inputs), output_ports(*inner, outputs),
                    Eigen::VectorXd::Zero(held_size(*inner, outputs)), initial_state_of(*inner)),
      inner_(std::move(inner)),
      method_(method),
      substeps_(substeps),
      inputs_(std::move(inputs)),
      outputs_(std::move(outputs)),
      derived_(std::move(derived)) {
  if (substeps_ < 1) throw std::logic_error("SampledSubsystem: substeps < 1");
  first_derived_ = num_outputs();
  for (const auto& d : derived_)
    declare_derived_output(d.name, inner_->block(d.inner.block).output_port(d.inner.port).size, "the inner signal");
  const CompiledDiagram* in = inner_.get();
  const int ny = held_size(*inner_, outputs_), nu = [&] {
    int n = 0;
    for (const auto& i : inputs_) n += i.size;
    return n;
  }();
  work_ = declare_scratch([in, ny, nu] {
    auto w = std::make_unique<Work>(*in);
    w->last_xd.resize(in->size());
    w->last_next.resize(in->size());
    w->derived_x.resize(in->size());
    w->last_u.resize(nu);
    w->last_y.resize(ny);
    return w;
  });
}

SampledSubsystem::~SampledSubsystem() = default;

void SampledSubsystem::evaluate(RunContext& c, double t, Eigen::VectorXd& x) const {
  if (!c.update_modes_and_outputs(t, x)) throw SimulationError("sampled subsystem: " + c.last_fault());
}

void SampledSubsystem::step(const Context& ctx, const Eigen::Ref<const Eigen::VectorXd>& xd,
                            const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> xd_next,
                            Eigen::Ref<Eigen::VectorXd> y) const {
  Work& w = *ctx.scratch(work_);
  const double t = ctx.time();
  if (w.have_last && w.last_t == t && (w.last_u.array() == u.array()).all() &&
      (w.last_xd.array() == xd.array()).all()) {
    xd_next = w.last_next;
    y = w.last_y;
    return;
  }
  // x_k with this hit's inputs in the inports.
  Eigen::VectorXd& x = w.x;
  x = xd;
  for (std::size_t i = 0, at = 0; i < inputs_.size(); ++i) {
    x.segment(inputs_[i].state_offset, inputs_[i].size) = u.segment(static_cast<Eigen::Index>(at), inputs_[i].size);
    at += static_cast<std::size_t>(inputs_[i].size);
  }
  RunContext& c = w.ctx;
  w.have_derived = false;  // the inner signals are this step's from here on
  const double T = period();
  c.set_segment_end(t + T);  // the inner blocks see the period [t_k, t_k+1) as one segment
  evaluate(c, t, x);
  for (std::size_t j = 0, at = 0; j < outputs_.size(); ++j) {
    const auto s = c.signal(outputs_[j].inner);
    y.segment(static_cast<Eigen::Index>(at), s.size()) = s;
    at += static_cast<std::size_t>(s.size());
  }
  if (method_ == Method::exact)
    advance_exactly(w, t, x);
  else
    advance_fixed_step(w, t, x);
  xd_next = x;
  w.have_last = true;
  w.last_t = t;
  w.last_u = u;
  w.last_xd = xd;
  w.last_next = xd_next;
  w.last_y = y;
}

// x_{k+1} by `substeps` steps of forward Euler or classic RK4 over the period, the inputs
// (inport states) and the modes held. Called right after evaluate(t, x).
void SampledSubsystem::advance_fixed_step(Work& w, double t, Eigen::VectorXd& x) const {
  RunContext& c = w.ctx;
  const double h = period() / substeps_;
  auto check = [&](int rc) {
    if (rc != 0) throw SimulationError("sampled subsystem: " + c.last_fault());
  };
  auto rhs = [&](double tt, const Eigen::VectorXd& xx, Eigen::VectorXd& k) { check(c.rhs(tt, xx.data(), k.data())); };
  for (int s = 0; s < substeps_; ++s) {
    const double ts = t + s * h;
    if (s == 0)  // at (t_k, x_k): the signals evaluate() left are those the derivatives read
      check(c.derivatives_from_signals(t, w.k1.data()));
    else
      rhs(ts, x, w.k1);
    if (method_ == Method::euler) {
      x += h * w.k1;
      continue;
    }
    w.stage = x + (h / 2) * w.k1;
    rhs(ts + h / 2, w.stage, w.k2);
    w.stage = x + (h / 2) * w.k2;
    rhs(ts + h / 2, w.stage, w.k3);
    w.stage = x + h * w.k3;
    rhs(ts + h, w.stage, w.k4);
    x += (h / 6) * (w.k1 + 2 * w.k2 + 2 * w.k3 + w.k4);
  }
}

// x_{k+1} = e^(M Ts) x_k, exact for x' = M x (the inports constant). The inner blocks must
// be linear and time-invariant: f(t_k, x_k) = M x_k is checked at every hit.
void SampledSubsystem::advance_exactly(Work& w, double t, Eigen::VectorXd& x) const {
  RunContext& c = w.ctx;
  const int n = static_cast<int>(x.size());
  if (!w.have_phi) {
    const SparsePattern& p = c.jacobian_pattern();
    std::vector<double> values(static_cast<std::size_t>(p.nnz()));
    const std::vector<double> scale(static_cast<std::size_t>(n), 1.0);
    if (c.jacobian(t, x.data(), scale.data(), values.data()) != 0)
      throw SimulationError("sampled subsystem (exact): " + c.last_fault());
    w.M = Eigen::MatrixXd::Zero(n, n);
    for (int col = 0; col < n; ++col)
      for (int q = p.colptr[static_cast<std::size_t>(col)]; q < p.colptr[static_cast<std::size_t>(col) + 1]; ++q)
        w.M(p.rowidx[static_cast<std::size_t>(q)], col) = values[static_cast<std::size_t>(q)];
    w.phi = (w.M * period()).exp();
    w.have_phi = true;
  }
  if (c.rhs(t, x.data(), w.k1.data()) != 0) throw SimulationError("sampled subsystem: " + c.last_fault());
  w.k2.noalias() = w.M * x;
  const double scale = std::max({1.0, w.k1.lpNorm<Eigen::Infinity>(), (w.M.cwiseAbs() * x.cwiseAbs()).maxCoeff()});
  const double off = (w.k1 - w.k2).lpNorm<Eigen::Infinity>();
  if (off > 1e-9 * scale)
    throw SimulationError(
        "sampled subsystem: method \"exact\" needs linear time-invariant inner blocks, but at t = " + fmt_number(t) +
        " their derivatives differ from M x (M their Jacobian) by " + fmt_number(off) + "; use \"rk4\" or \"euler\"");
  w.stage.noalias() = w.phi * x;
  x = w.stage;
}

void SampledSubsystem::calc_derived_output(int port, const Context& ctx, Eigen::Ref<Eigen::VectorXd> y) const {
  Work& w = *ctx.scratch(work_);
  // Between hits k and k+1 the inner signals are those of hit k: the inner states x_k
  // (committed) with the inputs u_k (held in x_{k+1}'s inports).
  const auto xk = committed_state(ctx);
  const auto next = next_state(ctx);
  const SampleTime& st = sample_time();
  const double k = std::floor((ctx.time() - st.offset) / st.period + 1e-9);
  const double tk = k >= 0 ? hit_time(static_cast<long>(k)) : ctx.time();
  Eigen::VectorXd& x = w.stage;
  x = xk;
  for (const auto& in : inputs_) x.segment(in.state_offset, in.size) = next.segment(in.state_offset, in.size);
  if (!(w.have_derived && w.derived_t == tk && (w.derived_x.array() == x.array()).all())) {
    w.derived_x = x;
    w.derived_t = tk;
    w.have_derived = true;
    w.ctx.set_segment_end(tk + st.period);
    evaluate(w.ctx, tk, x);
  }
  y = w.ctx.signal(derived_[static_cast<std::size_t>(port - first_derived_)].inner);
}

}  // namespace blocksim
