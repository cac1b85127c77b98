#include "framework/analysis/stiffness.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <limits>
#include <iomanip>
#include <sstream>

#include "framework/core/params.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

double radius(const Eigenvalues& ev) {
  double r = 0;
  for (const auto& l : ev) r = std::max(r, std::abs(l));
  return r;
}

std::string g4(double v) {  // four significant digits
  std::ostringstream o;
  o << std::setprecision(4) << v;
  return o.str();
}
std::string fmt_step(double h) {
  if (std::isinf(h)) return "unlimited";
  if (h == 0) return "none (eigenvalues on the imaginary axis)";
  return fmt_number(h) + " s";
}
}  // namespace

std::string modes_table(const std::vector<Mode>& modes) {
  std::ostringstream os;
  os << "  " << std::left << std::setw(24) << "mode [1/s]" << std::setw(9) << "damping" << std::setw(18)
     << "nat. freq [rad/s]"
     << " " << std::setw(16) << "time const [s]"
     << "blocks (participation)\n";
  for (const auto& m : modes) {
    std::string ev = g4(m.eigenvalue.real());
    if (m.pair) ev += " +- " + g4(m.eigenvalue.imag()) + "i";
    std::string who;
    for (const auto& [b, share] : m.blocks) {
      if (share < 0.1 && !who.empty()) break;  // the blocks that take part, not the noise
      who += (who.empty() ? "" : ", ") + b + " " + std::to_string(static_cast<int>(std::lround(100 * share))) + "%";
    }
    os << "  " << std::left << std::setw(24) << ev << std::setw(9) << g4(m.damping) << std::setw(18)
       << g4(m.natural_frequency) << " " << std::setw(16)
       << (std::isinf(m.time_constant) ? std::string("-") : g4(m.time_constant)) << who << "\n";
  }
  return os.str();
}

nlohmann::json modes_json(const std::vector<Mode>& modes) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& m : modes) {
    nlohmann::json blocks = nlohmann::json::array();
    for (const auto& [b, share] : m.blocks) blocks.push_back({{"block", b}, {"participation", share}});
    out.push_back(
        {{"eigenvalue", {m.eigenvalue.real(), m.eigenvalue.imag()}},
         {"conjugate_pair", m.pair},
         {"damping_ratio", m.damping},
         {"natural_frequency", m.natural_frequency},
         {"time_constant", std::isinf(m.time_constant) ? nlohmann::json(nullptr) : nlohmann::json(m.time_constant)},
         {"blocks", blocks}});
  }
  return out;
}

Eigen::MatrixXd finite_difference_jacobian(RunContext& d, double t, const Eigen::VectorXd& x) {
  const int n = d.size();
  Eigen::MatrixXd J(n, n);
  Eigen::VectorXd xp = x, fp(n), fm(n);
  for (int j = 0; j < n; ++j) {
    const double h = 1e-7 * std::max(1e-3, std::abs(x[j]));
    xp[j] = x[j] + h;
    d.rhs(t, xp.data(), fp.data());
    xp[j] = x[j] - h;
    d.rhs(t, xp.data(), fm.data());
    xp[j] = x[j];
    J.col(j) = (fp - fm) / (2 * h);
  }
  return J;
}

Eigenvalues eigenvalues_of(const Eigen::MatrixXd& J) {
  Eigenvalues out;
  if (J.size() == 0) return out;
  Eigen::EigenSolver<Eigen::MatrixXd> es(J, false);
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) out.push_back(es.eigenvalues()[i]);
  std::sort(out.begin(), out.end(), [](auto a, auto b) { return std::abs(a) > std::abs(b); });
  return out;
}

std::vector<Mode> modes_of(const Eigen::MatrixXd& J, const std::vector<std::string>& owner) {
  std::vector<Mode> modes;
  const Eigen::Index n = J.rows();
  if (n == 0) return modes;
  Eigen::EigenSolver<Eigen::MatrixXd> es(J, true);
  const Eigen::VectorXcd& lambda = es.eigenvalues();
  const Eigen::MatrixXcd V = es.eigenvectors();
  // Left eigenvectors: the rows of V^-1. A defective J (V singular) falls back to |v_k|^2.
  Eigen::FullPivLU<Eigen::MatrixXcd> lu(V);
  const bool invertible = lu.isInvertible() && lu.rcond() > 1e-12;
  const Eigen::MatrixXcd W = invertible ? Eigen::MatrixXcd(lu.inverse()) : Eigen::MatrixXcd();
  double rho = 0;
  for (Eigen::Index i = 0; i < n; ++i) rho = std::max(rho, std::abs(lambda[i]));
  std::vector<Eigen::Index> order;
  for (Eigen::Index i = 0; i < n; ++i)
    if (lambda[i].imag() >= -1e-12 * std::max(rho, 1e-300)) order.push_back(i);  // one of each conjugate pair
  std::sort(order.begin(), order.end(), [&](auto a, auto b) { return std::abs(lambda[a]) > std::abs(lambda[b]); });
  for (Eigen::Index i : order) {
    Mode m;
    m.eigenvalue = lambda[i];
    m.pair = std::abs(lambda[i].imag()) > 1e-12 * std::max(rho, 1e-300);
    if (!m.pair) m.eigenvalue = {lambda[i].real(), 0.0};
    m.natural_frequency = std::abs(lambda[i]);
    m.damping = m.natural_frequency > 0 ? -lambda[i].real() / m.natural_frequency : 0.0;
    m.time_constant = lambda[i].real() < 0 ? -1.0 / lambda[i].real() : kInf;
    std::vector<std::pair<std::string, double>> share;
    double total = 0;
    for (Eigen::Index k = 0; k < n; ++k) {
      const double pk = invertible ? std::abs(V(k, i) * W(i, k)) : std::norm(V(k, i));
      total += pk;
      const std::string& b = static_cast<std::size_t>(k) < owner.size() ? owner[static_cast<std::size_t>(k)] : "?";
      auto it = std::find_if(share.begin(), share.end(), [&](const auto& e) { return e.first == b; });
      if (it == share.end())
        share.push_back({b, pk});
      else
        it->second += pk;
    }
    for (auto& e : share) e.second = total > 0 ? e.second / total : 0.0;
    std::stable_sort(share.begin(), share.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
    m.blocks = std::move(share);
    modes.push_back(std::move(m));
  }
  return modes;
}

double euler_max_stable_step(const Eigenvalues& ev, double negligible) {
  const double rho = radius(ev);
  double h = kInf;
  for (const auto& l : ev) {
    if (std::abs(l) <= negligible * rho) continue;
    if (l.real() > negligible * rho) continue;  // a growing mode limits no step
    if (l.real() >= -negligible * rho) return 0.0;
    h = std::min(h, -2 * l.real() / std::norm(l));
  }
  return h;
}

double rk4_max_stable_step(const Eigenvalues& ev, double negligible) {
  const double rho = radius(ev);
  auto stable = [](std::complex<double> z) {
    const std::complex<double> R = 1.0 + z + z * z / 2.0 + z * z * z / 6.0 + z * z * z * z / 24.0;
    return std::abs(R) <= 1.0 + 1e-12;
  };
  double h = kInf;
  for (const auto& l : ev) {
    if (std::abs(l) <= negligible * rho || l.real() > negligible * rho) continue;
    // The stability region meets the ray h lambda in [0, h_max], h_max |lambda| < 3.
    const double top = 3.5 / std::abs(l);
    const int N = 3500;
    double lo = 0, hi = top;
    for (int k = 1; k <= N; ++k) {
      const double hk = top * k / N;
      if (!stable(hk * l)) {
        hi = hk;
        break;
      }
      lo = hk;
    }
    for (int k = 0; k < 60; ++k) (stable(0.5 * (lo + hi) * l) ? lo : hi) = 0.5 * (lo + hi);
    h = std::min(h, lo);
  }
  return h;
}

StiffnessPoint analyse_point(RunContext& d, double t, const Eigen::VectorXd& x) {
  StiffnessPoint p;
  p.t = t;
  const Eigen::MatrixXd J = finite_difference_jacobian(d, t, x);
  p.eigenvalues = eigenvalues_of(J);
  std::vector<std::string> owner(static_cast<std::size_t>(d.size()));
  const CompiledDiagram& cd = d.diagram();
  for (int b = 0; b < cd.num_blocks(); ++b)
    for (int k = 0; k < cd.block(b).num_states(); ++k)
      owner[static_cast<std::size_t>(cd.state_offset(b) + k)] = cd.block_name(b);
  p.modes = modes_of(J, owner);
  p.spectral_radius = radius(p.eigenvalues);
  double lo = kInf, hi = 0;
  for (const auto& l : p.eigenvalues) {
    if (l.real() > 1e-9 * p.spectral_radius) ++p.unstable;
    if (l.real() < -1e-9 * p.spectral_radius) {
      lo = std::min(lo, -l.real());
      hi = std::max(hi, -l.real());
    }
  }
  p.stiffness_ratio = hi > 0 ? hi / lo : 1.0;
  p.euler_step = euler_max_stable_step(p.eigenvalues);
  p.rk4_step = rk4_max_stable_step(p.eigenvalues);
  return p;
}

std::vector<double> default_stiffness_times(const SimulationSettings& s) {
  const double span = s.t_final - s.t_start;
  return {s.t_start + 0.02 * span, s.t_start + 0.25 * span, s.t_start + 0.5 * span, s.t_start + 0.75 * span, s.t_final};
}

StiffnessReport stiffness_report(const CompiledDiagram& diagram, const SimulationSettings& reference,
                                 const std::vector<double>& times) {
  StiffnessReport rep;
  rep.euler_step = rep.rk4_step = kInf;
  for (double t : times) {
    SimulationSettings s = reference;
    s.t_final = t;
    if (!(t > s.t_start)) continue;
    RunContext d(diagram);  // left at t with the run's modes, for the Jacobian
    SimulationResult r = simulate(d, s);
    if (!r.complete) {
      rep.failure = "the reference run failed before t = " + fmt_number(t) + ": " + r.failure;
      break;
    }
    StiffnessPoint p = analyse_point(d, t, r.x_final);
    rep.spectral_radius = std::max(rep.spectral_radius, p.spectral_radius);
    rep.stiffness_ratio = std::max(rep.stiffness_ratio, p.stiffness_ratio);
    rep.euler_step = std::min(rep.euler_step, p.euler_step);
    rep.rk4_step = std::min(rep.rk4_step, p.rk4_step);
    rep.points.push_back(std::move(p));
  }
  rep.span = reference.t_final - reference.t_start;
  rep.stiffness_index = rep.spectral_radius * rep.span;
  rep.stiff = rep.stiffness_ratio >= StiffnessReport::kRatio || rep.stiffness_index >= StiffnessReport::kIndex;
  return rep;
}

std::string StiffnessReport::verdict() const {
  const bool by_ratio = stiffness_ratio >= kRatio, by_index = stiffness_index >= kIndex;
  const std::string ratio = "stiffness ratio " + fmt_number(stiffness_ratio) + (by_ratio ? " >= " : " < ") + "1e3";
  const std::string index =
      "spectral radius x run length " + fmt_number(stiffness_index) + (by_index ? " >= " : " < ") + "1e4";
  if (!stiff) return "not stiff: " + ratio + " and " + index;
  if (by_ratio && by_index) return "STIFF: " + ratio + " and " + index;
  return "STIFF: " + (by_ratio ? ratio + " (" + index + ")" : index + " (" + ratio + ")");
}

nlohmann::json StiffnessReport::to_json() const {
  auto step = [](double h) { return std::isinf(h) ? nlohmann::json(nullptr) : nlohmann::json(h); };
  nlohmann::json j = {{"stiff", stiff},
                      {"verdict", points.empty() ? "" : verdict()},
                      {"rule",
                       "stiff when the stiffness ratio max|Re|/min|Re| >= 1e3 or the spectral radius x the run "
                       "length >= 1e4"},
                      {"spectral_radius", spectral_radius},
                      {"stiffness_ratio", stiffness_ratio},
                      {"stiffness_index", stiffness_index},
                      {"euler_max_stable_step", step(euler_step)},
                      {"rk4_max_stable_step", step(rk4_step)},
                      {"failure", failure}};
  j["points"] = nlohmann::json::array();
  for (const auto& p : points) {
    nlohmann::json ev = nlohmann::json::array();
    for (const auto& l : p.eigenvalues) ev.push_back({l.real(), l.imag()});
    j["points"].push_back({{"t", p.t},
                           {"eigenvalues", ev},
                           {"modes", modes_json(p.modes)},
                           {"spectral_radius", p.spectral_radius},
                           {"stiffness_ratio", p.stiffness_ratio},
                           {"unstable_eigenvalues", p.unstable},
                           {"euler_max_stable_step", step(p.euler_step)},
                           {"rk4_max_stable_step", step(p.rk4_step)}});
  }
  return j;
}

std::string StiffnessReport::to_text() const {
  std::ostringstream os;
  if (points.empty()) {
    os << "stiffness: not determined, no point was reached";
    if (!failure.empty()) os << " (" << failure << ")";
    os << "\n";
    return os.str();
  }
  os << "stiffness: " << verdict() << "\n"
     << "  (stiff when the stiffness ratio max|Re|/min|Re| >= 1e3 or the spectral radius "
     << fmt_number(spectral_radius) << " 1/s x the run length " << fmt_number(span) << " s >= 1e4)\n";
  os << "largest stable step: explicit Euler " << fmt_step(euler_step) << ", RK4 " << fmt_step(rk4_step) << "\n";
  for (const auto& p : points) {
    os << "t = " << fmt_number(p.t) << ": rho = " << fmt_number(p.spectral_radius)
       << ", ratio = " << fmt_number(p.stiffness_ratio) << ", Euler h <= " << fmt_step(p.euler_step)
       << ", RK4 h <= " << fmt_step(p.rk4_step);
    if (p.unstable) os << ", " << p.unstable << " growing mode(s)";
    os << "\n" << modes_table(p.modes);
  }
  if (!failure.empty()) os << "stopped: " << failure << "\n";
  return os.str();
}

}  // namespace blocksim
