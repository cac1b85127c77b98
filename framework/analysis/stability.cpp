#include "framework/analysis/stability.hpp"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "blocks/arm/computed_torque_law.hpp"
#include "blocks/arm/high_gain_observer.hpp"
#include "blocks/arm/two_link_arm.hpp"
#include "framework/solve/run_context.hpp"
#include "framework/solve/simulator.hpp"
#include "blocks/arm/uncertainty_estimator_45.hpp"
#include "framework/core/params.hpp"

namespace blocksim {

Eigen::MatrixXd composite_matrix(const Eigen::VectorXd& K1, const Eigen::VectorXd& K2, double h1, double h2,
                                 Coupling coupling) {
  const Eigen::Index n = K1.size();
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(4 * n, 4 * n);
  // tracking error (60): [e; e']' = [[0, I], [-K1, -K2]] [e; e'] + [[H2, 0], [0, 0]] e_obs
  A.block(0, n, n, n).setIdentity();
  A.block(n, 0, n, n) = (-K1).asDiagonal();
  A.block(n, n, n, n) = (-K2).asDiagonal();
  // (60) as printed: B = [[H2, 0], [0, 0]]; (59): e'' + K2 e' + K1 e = H2 e_obs,y
  A.block(coupling == Coupling::as_printed_60 ? 0 : n, 2 * n, n, n) = h2 * Eigen::MatrixXd::Identity(n, n);
  // observer error (54): e_obs' = [[-H1, I], [-H2, 0]] e_obs
  A.block(2 * n, 2 * n, n, n) = -h1 * Eigen::MatrixXd::Identity(n, n);
  A.block(2 * n, 3 * n, n, n).setIdentity();
  A.block(3 * n, 2 * n, n, n) = -h2 * Eigen::MatrixXd::Identity(n, n);
  return A;
}

namespace {
Eigen::VectorXd sym_eigenvalues(const Eigen::MatrixXd& M) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (M + M.transpose()), Eigen::EigenvaluesOnly);
  return es.eigenvalues();  // ascending
}
}  // namespace

StabilityReport stability_report(const CompiledDiagram& d, double q, const SimulationSettings& settings,
                                 const std::vector<double>& times) {
  StabilityReport rep = stability_report(d, q);
  int plant = -1;
  for (int b = 0; b < d.num_blocks() && plant < 0; ++b)
    if (dynamic_cast<const blocks::TwoLinkArm*>(&d.block(b))) plant = b;
  for (int b = 0; b < d.num_blocks(); ++b) {
    const auto* o = dynamic_cast<const blocks::HighGainObserver*>(&d.block(b));
    if (!o) continue;
    GammaEstimate g;
    g.observer = d.block_name(b);
    if (plant < 0) {
      g.failure = "no two_link_arm plant whose state [q; qd] the observer estimates";
      rep.gammas.push_back(g);
      continue;
    }
    g.plant = d.block_name(plant);
    const int n = 2, xp = d.state_offset(plant), xo = d.state_offset(b);
    for (double t : times) {
      RunContext ctx(d);
      SimulationSettings s = settings;
      s.t_final = t;
      s.output_interval = t - settings.t_start;  // no rows needed, only the end state
      const SimulationResult r = simulate(ctx, s);
      if (!r.complete) {
        g.failure = "the run to t = " + fmt_number(t) + " failed: " + r.failure;
        break;
      }
      Eigen::VectorXd f(d.size());
      if (ctx.rhs(t, r.x_final.data(), f.data()) < 0) {
        g.failure = "the right-hand side failed at t = " + fmt_number(t) + ": " + ctx.last_fault();
        break;
      }
      const Eigen::VectorXd e = r.x_final.segment(xp, 2 * n) - r.x_final.segment(xo, 2 * n);
      const Eigen::VectorXd ed = f.segment(xp, 2 * n) - f.segment(xo, 2 * n);
      const Eigen::VectorXd delta = ed.tail(n) + o->h2() * e.head(n);  // (54): e2' = -H2 e1 + delta
      const double gamma = e.norm() > 0 ? delta.norm() / e.norm() : (delta.norm() > 0 ? INFINITY : 0.0);
      g.times.push_back(t);
      g.gamma.push_back(gamma);
      if (gamma > g.largest || g.times.size() == 1) g.largest = gamma, g.at = t;
    }
    rep.gammas.push_back(g);
  }
  return rep;
}

StabilityReport stability_report(const CompiledDiagram& d, double q) {
  StabilityReport rep;
  std::vector<std::pair<std::string, std::pair<Eigen::VectorXd, Eigen::VectorXd>>> laws;
  std::vector<std::pair<std::string, std::pair<double, double>>> observers;
  for (int b = 0; b < d.num_blocks(); ++b) {
    const Block& blk = d.block(b);
    if (const auto* e = dynamic_cast<const blocks::UncertaintyEstimator45*>(&blk)) {
      const Eigen::Index n = e->K1().size();
      Eigen::MatrixXd A1 = Eigen::MatrixXd::Zero(2 * n, 2 * n);
      A1.topRightCorner(n, n).setIdentity();
      A1.bottomLeftCorner(n, n) = (-e->K1()).asDiagonal();
      A1.bottomRightCorner(n, n) = (-e->K2()).asDiagonal();
      EstimatorCheck c;
      c.block = d.block_name(b);
      c.solved_from_q = e->P_solved_from_Q();
      c.eigenvalues = sym_eigenvalues(A1.transpose() * e->P() + e->P() * A1);
      c.negative_definite = c.eigenvalues.maxCoeff() < 0;
      rep.estimators.push_back(c);
    } else if (const auto* l = dynamic_cast<const blocks::ComputedTorqueLaw*>(&blk)) {
      laws.push_back({d.block_name(b), {l->K1(), l->K2()}});
    } else if (const auto* o = dynamic_cast<const blocks::HighGainObserver*>(&blk)) {
      observers.push_back({d.block_name(b), {o->h1(), o->h2()}});
    }
  }
  for (const auto& [law, gains] : laws)
    for (const auto& [obs, h] : observers)
      for (Coupling coupling : {Coupling::as_printed_60, Coupling::as_derived_59}) {
        CompositeCheck c;
        c.law = law;
        c.observer = obs;
        c.coupling = coupling;
        c.q = q;
        const Eigen::MatrixXd A = composite_matrix(gains.first, gains.second, h.first, h.second, coupling);
        const Eigen::VectorXcd ev = A.eigenvalues();
        c.poles.assign(ev.data(), ev.data() + ev.size());
        std::sort(c.poles.begin(), c.poles.end(), [](auto a, auto b) {
          return std::abs(a) > std::abs(b) || (std::abs(a) == std::abs(b) && a.imag() > b.imag());
        });
        c.hurwitz = std::all_of(c.poles.begin(), c.poles.end(), [](auto p) { return p.real() < 0; });
        if (c.hurwitz) {
          const Eigen::MatrixXd Q = q * Eigen::MatrixXd::Identity(A.rows(), A.cols());
          const Eigen::MatrixXd P = blocks::UncertaintyEstimator45::solve_lyapunov(A, Q);
          const Eigen::VectorXd pe = sym_eigenvalues(P);
          c.lambda_min_P = pe.minCoeff();
          c.lambda_max_P = pe.maxCoeff();
          c.lyapunov_residual = (A.transpose() * P + P * A + Q).cwiseAbs().maxCoeff() / q;
          c.gamma_bound = q / (2.0 * c.lambda_max_P);
        }
        rep.composites.push_back(c);
      }
  return rep;
}

nlohmann::json StabilityReport::to_json() const {
  nlohmann::json j = {{"estimators_45", nlohmann::json::array()}, {"composite", nlohmann::json::array()}};
  for (const auto& e : estimators)
    j["estimators_45"].push_back(
        {{"block", e.block},
         {"P", e.solved_from_q ? "solved from Q (39)" : "given"},
         {"eigenvalues_A1tP_PA1",
          std::vector<double>(e.eigenvalues.data(), e.eigenvalues.data() + e.eigenvalues.size())},
         {"negative_definite", e.negative_definite}});
  for (const auto& c : composites) {
    nlohmann::json poles = nlohmann::json::array();
    for (auto p : c.poles) poles.push_back({p.real(), p.imag()});
    nlohmann::json cj = {{"law", c.law},
                         {"observer", c.observer},
                         {"coupling", c.coupling == Coupling::as_printed_60 ? "B of (60) as printed" : "B from (59)"},
                         {"poles", poles},
                         {"hurwitz", c.hurwitz},
                         {"q", c.q}};
    if (c.hurwitz) {
      cj["lambda_min_P"] = c.lambda_min_P;
      cj["lambda_max_P"] = c.lambda_max_P;
      cj["lyapunov_residual"] = c.lyapunov_residual;
      cj["gamma_bound"] = c.gamma_bound;
    }
    j["composite"].push_back(cj);
  }
  j["gamma_on_the_run"] = nlohmann::json::array();
  for (const auto& g : gammas) {
    nlohmann::json gj = {{"observer", g.observer}, {"plant", g.plant}, {"times", g.times}, {"gamma", g.gamma}};
    if (!g.times.empty()) gj["largest"] = {{"gamma", g.largest}, {"t", g.at}};
    if (!g.failure.empty()) gj["failure"] = g.failure;
    j["gamma_on_the_run"].push_back(gj);
  }
  return j;
}

std::string StabilityReport::to_text() const {
  std::ostringstream os;
  if (estimators.empty() && composites.empty())
    os << "no uncertainty_estimator_45 block, and no NMPC or feedback-linearization law with a high-gain observer: "
          "nothing to check\n";
  for (const auto& e : estimators) {
    os << "estimator (45) \"" << e.block << "\": P " << (e.solved_from_q ? "solved from Q by (39)" : "given")
       << "; eigenvalues of A1^T P + P A1 from " << fmt_number(e.eigenvalues.minCoeff()) << " to "
       << fmt_number(e.eigenvalues.maxCoeff()) << ": "
       << (e.negative_definite ? "negative definite, (39) holds with Q = -(A1^T P + P A1) > 0"
                               : "NOT negative definite: no Q > 0 satisfies (39) with this P, so the Lyapunov "
                                 "argument of section 4 does not apply")
       << "\n";
  }
  for (const auto& c : composites) {
    os << "composite system (63), law \"" << c.law << "\" with observer \"" << c.observer << "\", "
       << (c.coupling == Coupling::as_printed_60 ? "B of (60) as printed ([[H2, 0], [0, 0]])"
                                                 : "B from (59) ([[0, 0], [H2, 0]])")
       << ": ";
    if (!c.hurwitz) {
      os << "A is NOT Hurwitz (a pole with Re >= 0): the gains do not stabilise the error dynamics\n";
      continue;
    }
    os << "A is Hurwitz (slowest pole Re = "
       << fmt_number(
              std::max_element(c.poles.begin(), c.poles.end(), [](auto a, auto b) { return a.real() < b.real(); })
                  ->real())
       << ")\n  (64) with Q = " << fmt_number(c.q) << " I: lambda(P) in [" << fmt_number(c.lambda_min_P) << ", "
       << fmt_number(c.lambda_max_P) << "], residual " << fmt_number(c.lyapunov_residual)
       << "\n  (69): V' < 0 while gamma < lambda_min(Q) / (2 lambda_max(P)) = " << fmt_number(c.gamma_bound)
       << " (gamma bounds the observer disturbance, |delta| <= gamma |e_obs|)\n";
  }
  for (const auto& g : gammas) {
    if (!g.failure.empty()) {
      os << "gamma on the run (observer \"" << g.observer << "\"): not measured: " << g.failure << "\n";
      continue;
    }
    if (g.times.empty()) continue;
    os << "gamma on the run (observer \"" << g.observer << "\", plant \"" << g.plant << "\"): |delta| / |e_obs| at "
       << g.times.size() << " times, largest " << fmt_number(g.largest) << " at t = " << fmt_number(g.at) << "\n";
    for (const auto& c : composites)
      if (c.observer == g.observer && c.hurwitz)
        os << "  against the bound for B " << (c.coupling == Coupling::as_printed_60 ? "as printed (60)" : "from (59)")
           << ": " << (g.largest < c.gamma_bound ? "within it" : "beyond it")
           << ", gamma / bound = " << fmt_number(g.largest / c.gamma_bound) << "\n";
  }
  return os.str();
}

}  // namespace blocksim
