#include "framework/analysis/linearize.hpp"

#include <cmath>
#include <complex>
#include <iomanip>
#include <sstream>

#include "framework/core/diagnostics.hpp"
#include "framework/core/params.hpp"
#include "framework/solve/simulator.hpp"

#include <Eigen/Dense>

namespace blocksim {

std::vector<ScalarSignal> resolve_scalar_signals(const CompiledDiagram& d, const std::vector<std::string>& names,
                                                 const std::string& option) {
  std::vector<ScalarSignal> out;
  for (const auto& name : names) {
    std::string ref = name;
    int element = -1;
    if (const auto br = name.rfind('['); br != std::string::npos && name.back() == ']') {
      ref = name.substr(0, br);
      const std::string idx = name.substr(br + 1, name.size() - br - 2);
      if (idx.empty() || idx.size() > 9 || idx.find_first_not_of("0123456789") != std::string::npos)
        throw InputError(option + ": \"" + name + "\": the index in [] must be a whole number");
      element = std::stoi(idx);
    }
    const auto dot = ref.rfind('.');
    if (dot == std::string::npos || dot == 0 || dot + 1 == ref.size())
      throw InputError(option + ": \"" + name + "\" is not \"block.port\" or \"block.port[i]\"");
    const std::string bn = ref.substr(0, dot), pn = ref.substr(dot + 1);
    const int b = d.find_block(bn);
    if (b < 0) throw InputError(option + ": \"" + name + "\": no block named \"" + bn + "\"");
    const Block& blk = d.block(b);
    const int p = blk.find_output(pn);
    if (p < 0) {
      std::string list;
      for (int i = 0; i < blk.num_outputs(); ++i) list += (list.empty() ? "" : ", ") + blk.output_port(i).name;
      throw InputError(option + ": \"" + name + "\": block \"" + bn + "\" has no output port \"" + pn +
                       "\" (outputs: " + (list.empty() ? "none" : list) + ")");
    }
    const int size = blk.output_port(p).size;
    if (element >= size)
      throw InputError(option + ": \"" + name + "\": " + ref + " has " + std::to_string(size) + " element(s), " + ref +
                       "[0] to " + ref + "[" + std::to_string(size - 1) + "]");
    const int base = d.signal_offset({b, p});
    for (int i = element < 0 ? 0 : element; i < (element < 0 ? size : element + 1); ++i)
      out.push_back({ref + "[" + std::to_string(i) + "]", base + i});
  }
  return out;
}

namespace {
// A central-difference step for a value of size v: relative, with a floor.
double step_for(double v) { return 1e-5 * std::max(1e-2, std::abs(v)); }
}  // namespace

LinearModel linearize(RunContext& ctx, double t, const Eigen::VectorXd& x, const std::vector<ScalarSignal>& inputs,
                      const std::vector<ScalarSignal>& outputs) {
  const CompiledDiagram& d = ctx.diagram();
  const int n = d.size(), m = static_cast<int>(inputs.size()), p = static_cast<int>(outputs.size());
  LinearModel lin;
  lin.t = t;
  lin.x = x;
  std::vector<std::string> owner(static_cast<std::size_t>(n));
  for (int b = 0; b < d.num_blocks(); ++b)
    for (int k = 0; k < d.block(b).num_states(); ++k) {
      owner[static_cast<std::size_t>(d.state_offset(b) + k)] = d.block_name(b);
      lin.states.push_back(d.block_name(b) + ".x[" + std::to_string(k) + "]");
    }
  for (const auto& s : inputs) lin.inputs.push_back(s.name);
  for (const auto& s : outputs) lin.outputs.push_back(s.name);
  lin.A.resize(n, n);
  lin.B.resize(n, m);
  lin.C.resize(p, n);
  lin.D.resize(p, m);

  Eigen::VectorXd xp = x, fp(n), fm(n), yp(p), ym(p);
  auto evaluate = [&](const Eigen::VectorXd& at, Eigen::VectorXd& f, Eigen::VectorXd& y) {
    if (ctx.rhs(t, at.data(), f.data()) < 0)
      throw SimulationError("linearize: the right-hand side failed: " + ctx.last_fault());
    if (p > 0) {
      ctx.eval_outputs(t, at.data());
      for (int i = 0; i < p; ++i) y[i] = ctx.signal_buffer()[outputs[static_cast<std::size_t>(i)].offset];
    }
  };
  ctx.perturbations().clear();
  for (int j = 0; j < n; ++j) {  // A and C: the states
    const double h = step_for(x[j]);
    xp[j] = x[j] + h;
    evaluate(xp, fp, yp);
    xp[j] = x[j] - h;
    evaluate(xp, fm, ym);
    xp[j] = x[j];
    lin.A.col(j) = (fp - fm) / (2 * h);
    if (p > 0) lin.C.col(j) = (yp - ym) / (2 * h);
  }
  // B and D: each input signal perturbed where it is computed, about its value at the point.
  ctx.eval_outputs(t, x.data());
  std::vector<double> u0;
  for (const auto& s : inputs) u0.push_back(ctx.signal_buffer()[s.offset]);
  ctx.perturbations().assign(1, SignalPerturbation{});
  for (int j = 0; j < m; ++j) {
    const double h = step_for(u0[static_cast<std::size_t>(j)]);
    ctx.perturbations()[0] = {inputs[static_cast<std::size_t>(j)].offset, h};
    evaluate(x, fp, yp);
    ctx.perturbations()[0].delta = -h;
    evaluate(x, fm, ym);
    lin.B.col(j) = (fp - fm) / (2 * h);
    if (p > 0) lin.D.col(j) = (yp - ym) / (2 * h);
  }
  ctx.perturbations().clear();
  lin.modes = modes_of(lin.A, owner);
  return lin;
}

Eigen::VectorXd trim(RunContext& ctx, double t, const Eigen::VectorXd& x0, TrimInfo& info, double tol,
                     int max_iterations) {
  const int n = static_cast<int>(x0.size());
  Eigen::VectorXd x = x0, f(n), fn(n), xn(n);
  auto rhs = [&](const Eigen::VectorXd& at, Eigen::VectorXd& out) {
    if (ctx.rhs(t, at.data(), out.data()) < 0)
      throw SimulationError("trim: the right-hand side failed: " + ctx.last_fault());
    return out.size() ? out.lpNorm<Eigen::Infinity>() : 0.0;
  };
  double r = rhs(x, f);
  info = {};
  for (int it = 0; it < max_iterations && !(r <= tol); ++it) {
    const Eigen::MatrixXd J = linearize(ctx, t, x, {}, {}).A;
    const Eigen::VectorXd step = J.completeOrthogonalDecomposition().solve(-f);
    double lambda = 1.0, rn = r;
    for (int halving = 0; halving < 30; ++halving, lambda *= 0.5) {
      xn = x + lambda * step;
      rn = rhs(xn, fn);
      if (std::isfinite(rn) && rn < r) break;
    }
    if (!(rn < r)) break;  // no step reduces the residual: a local minimum of |f|, not a root
    x = xn;
    f = fn;
    r = rn;
    info.iterations = it + 1;
  }
  info.residual = r;
  if (!(r <= tol))
    throw SimulationError("trim: no equilibrium found: max |dx/dt| = " + fmt_number(r) + " after " +
                          std::to_string(info.iterations) + " Newton steps (tolerance " + fmt_number(tol) +
                          "); start elsewhere (--at, --state) or check that the inputs allow one");
  return x;
}

std::vector<double> log_frequencies(double from, double to, int points) {
  if (!(from > 0) || !(to > from) || points < 2)
    throw InputError("frequencies: need 0 < from < to and at least 2 points, got from = " + fmt_number(from) +
                     ", to = " + fmt_number(to) + ", points = " + std::to_string(points));
  std::vector<double> w;
  const double a = std::log10(from), b = std::log10(to);
  for (int k = 0; k < points; ++k) w.push_back(std::pow(10.0, a + (b - a) * k / (points - 1)));
  return w;
}

namespace {
std::complex<double> transfer(const LinearModel& m, int input, int output, double w) {
  const Eigen::Index n = m.A.rows();
  std::complex<double> g = m.D(output, input);
  if (n == 0) return g;
  Eigen::MatrixXcd M = -m.A.cast<std::complex<double>>();
  M.diagonal().array() += std::complex<double>(0.0, w);
  const Eigen::VectorXcd v = M.partialPivLu().solve(m.B.col(input).cast<std::complex<double>>());
  return g + (m.C.row(output).cast<std::complex<double>>() * v)(0);
}
constexpr double kPi = 3.14159265358979323846;
double deg(double rad) { return rad * 180.0 / kPi; }
// arg(g) in degrees on the branch nearest `near`.
double phase_near(std::complex<double> g, double near) {
  double p = deg(std::arg(g));
  p += 360.0 * std::round((near - p) / 360.0);
  return p;
}
}  // namespace

FrequencyResponse frequency_response(const LinearModel& m, int input, int output, const std::vector<double>& omega) {
  FrequencyResponse fr;
  fr.input = m.inputs.at(static_cast<std::size_t>(input));
  fr.output = m.outputs.at(static_cast<std::size_t>(output));
  fr.omega = omega;
  double prev = 0.0;
  for (std::size_t k = 0; k < omega.size(); ++k) {
    const std::complex<double> g = transfer(m, input, output, omega[k]);
    const double p = k == 0 ? deg(std::arg(g)) : phase_near(g, prev);
    fr.magnitude_db.push_back(20.0 * std::log10(std::abs(g)));
    fr.phase_deg.push_back(p);
    prev = p;
  }
  // The first crossing in each bracket, refined by bisection in log(omega).
  auto refine = [&](std::size_t k, auto&& value) {
    double lo = std::log(omega[k]), hi = std::log(omega[k + 1]);
    const double vlo = value(std::exp(lo), fr.phase_deg[k]);
    for (int i = 0; i < 80; ++i) {
      const double mid = 0.5 * (lo + hi);
      const double v = value(std::exp(mid), fr.phase_deg[k]);
      if ((v > 0) == (vlo > 0))
        lo = mid;
      else
        hi = mid;
    }
    return std::exp(0.5 * (lo + hi));
  };
  auto mag = [&](double w, double) { return 20.0 * std::log10(std::abs(transfer(m, input, output, w))); };
  // phase + 180 reduced to the branch through -180 + 360 j nearest the bracket's start.
  for (std::size_t k = 0; k + 1 < omega.size(); ++k) {
    if (!fr.gain_crossover && (fr.magnitude_db[k] > 0) != (fr.magnitude_db[k + 1] > 0)) {
      const double w = refine(k, mag);
      fr.gain_crossover = w;
      fr.phase_margin_deg = 180.0 + phase_near(transfer(m, input, output, w), fr.phase_deg[k]);
      // the margin is taken on the branch nearest -180
      *fr.phase_margin_deg -= 360.0 * std::round(*fr.phase_margin_deg / 360.0);
    }
    if (!fr.phase_crossover) {
      const double a = fr.phase_deg[k] + 180.0, b = fr.phase_deg[k + 1] + 180.0;
      const double j = std::round(a / 360.0);  // the -180 + 360 j line nearest the start
      if ((a - 360.0 * j > 0) != (b - 360.0 * j > 0) && std::abs(b - a) < 180.0) {
        auto ph = [&](double w, double near) {
          return phase_near(transfer(m, input, output, w), near) + 180.0 - 360.0 * j;
        };
        const double w = refine(k, ph);
        fr.phase_crossover = w;
        fr.gain_margin_db = -mag(w, 0.0);
      }
    }
  }
  return fr;
}

LinearModel linearize_at(const CompiledDiagram& d, const SimulationSettings& settings, double t,
                         const std::vector<ScalarSignal>& inputs, const std::vector<ScalarSignal>& outputs,
                         const OperatingPoint& at) {
  RunContext ctx(d);
  Eigen::VectorXd x(d.size());
  if (t > settings.t_start) {
    SimulationSettings s = settings;
    s.t_final = t;
    const SimulationResult r = simulate(ctx, s);  // leaves ctx at t with the run's modes
    if (!r.complete) throw SimulationError("linearize: the run to t = " + fmt_number(t) + " failed: " + r.failure);
    x = r.x_final;
  } else {
    ctx.reset();
    d.initial_state(x);
    ctx.update_modes(t, x, nullptr);
  }
  if (at.state) {
    if (at.state->size() != x.size())
      throw InputError("--state: the diagram has " + std::to_string(x.size()) + " states, got " +
                       std::to_string(at.state->size()) + " values");
    x = *at.state;
  }
  std::optional<TrimInfo> info;
  if (at.trim) {
    info.emplace();
    x = trim(ctx, t, x, *info);
  }
  LinearModel m = linearize(ctx, t, x, inputs, outputs);
  m.trim = info;
  return m;
}

nlohmann::json LinearModel::to_json() const {
  auto matrix = [](const Eigen::MatrixXd& M) {
    nlohmann::json rows = nlohmann::json::array();
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      nlohmann::json r = nlohmann::json::array();
      for (Eigen::Index j = 0; j < M.cols(); ++j) r.push_back(M(i, j));
      rows.push_back(r);
    }
    return rows;
  };
  nlohmann::json j = {{"t", t},
                      {"states", states},
                      {"inputs", inputs},
                      {"outputs", outputs},
                      {"x", std::vector<double>(x.data(), x.data() + x.size())},
                      {"A", matrix(A)},
                      {"B", matrix(B)},
                      {"C", matrix(C)},
                      {"D", matrix(D)},
                      {"modes", modes_json(modes)}};
  if (trim) j["trim"] = {{"iterations", trim->iterations}, {"residual", trim->residual}};
  return j;
}

std::string LinearModel::to_text() const {
  std::ostringstream os;
  os << "linearized at t = " << fmt_number(t) << ": " << states.size() << " states, " << inputs.size() << " inputs, "
     << outputs.size() << " outputs\n";
  auto list = [&](const char* what, const std::vector<std::string>& v) {
    if (v.empty()) return;
    os << what << ":";
    for (const auto& s : v) os << " " << s;
    os << "\n";
  };
  if (trim)
    os << "operating point: an equilibrium (trim: " << trim->iterations
       << " Newton steps, max |dx/dt| = " << fmt_number(trim->residual) << ")\n";
  if (trim || x.size() <= 12) {
    os << "x:";
    for (Eigen::Index i = 0; i < x.size(); ++i)
      os << " " << states[static_cast<std::size_t>(i)] << "=" << fmt_number(x[i]);
    os << "\n";
  }
  list("inputs", inputs);
  list("outputs", outputs);
  if (!inputs.empty() && !outputs.empty() && A.rows() == 0) os << "D =\n" << D << "\n";
  os << "poles (eigenvalues of A):\n" << modes_table(modes);
  return os.str();
}

}  // namespace blocksim
