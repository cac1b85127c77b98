#include "framework/linearize.hpp"

#include <cmath>
#include <iomanip>
#include <sstream>

#include "framework/diagnostics.hpp"
#include "framework/params.hpp"
#include "framework/simulator.hpp"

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
      throw InputError(option + ": \"" + name + "\": block \"" + bn + "\" has no output port \"" + pn + "\" (outputs: " +
                       (list.empty() ? "none" : list) + ")");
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
    if (ctx.rhs(t, at.data(), f.data()) < 0) throw SimulationError("linearize: the right-hand side failed: " + ctx.last_fault());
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

LinearModel linearize_at(const CompiledDiagram& d, const SimulationSettings& settings, double t,
                         const std::vector<ScalarSignal>& inputs, const std::vector<ScalarSignal>& outputs) {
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
  return linearize(ctx, t, x, inputs, outputs);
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
  return {{"t", t},        {"states", states}, {"inputs", inputs}, {"outputs", outputs}, {"A", matrix(A)},
          {"B", matrix(B)}, {"C", matrix(C)},   {"D", matrix(D)},   {"modes", modes_json(modes)}};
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
  list("inputs", inputs);
  list("outputs", outputs);
  if (!inputs.empty() && !outputs.empty() && A.rows() == 0) os << "D =\n" << D << "\n";
  os << "poles (eigenvalues of A):\n" << modes_table(modes);
  return os.str();
}

}  // namespace blocksim
