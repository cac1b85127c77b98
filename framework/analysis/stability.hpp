// `blocksim stability`: the paper's Lyapunov arguments checked on a diagram's own gains.
//
// * Estimator (45), section 4: P must satisfy (39), A1^T P + P A1 = -Q with Q > 0, for
//   A1 = [[0, I], [-K1, -K2]]. The report gives the eigenvalues of A1^T P + P A1 for the
//   block's P (given, or solved from its Q) and whether it is negative definite: with the
//   paper's P = 1e6 I it is not (its (1,1) block is zero).
// * The composite system (63) of section 6, tracking error of the law with the observer
//   error: A = [[A, B], [0, H]] with A = [[0, I], [-K1, -K2]], B = [[H2, 0], [0, 0]],
//   H = [[-H1, I], [-H2, 0]], from the law's K1, K2 and the observer's h1, h2. If A is
//   Hurwitz, P solves (64) A^T P + P A = -Q (Q = q I), and (69) bounds the disturbance
//   gain of the observer: V' < 0 while gamma < lambda_min(Q) / (2 lambda_max(P)).
//   The paper's B of (60) puts H2 e_obs into the first row (the velocity equation), while
//   (59), from which it is derived, puts it into the second (the acceleration): both are
//   checked. The poles are the same (A is block triangular); P and the bound differ.
//   Whether the loop meets the bound is measured on its run: at chosen times the observer
//   error e_obs = x - x_hat of the plant (the two_link_arm block) and its derivative give
//   delta = e_obs2' + H2 e_obs1 (from (54)), and gamma(t) = |delta| / |e_obs|; the largest
//   is compared with the bound.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <complex>
#include <string>
#include <vector>

#include "framework/solve/compiled_diagram.hpp"
#include "framework/solve/settings.hpp"

namespace blocksim {

struct EstimatorCheck {
  std::string block;
  bool solved_from_q = false;
  Eigen::VectorXd eigenvalues;  // of A1^T P + P A1, ascending
  bool negative_definite = false;
};

// Where the observer error enters the tracking-error dynamics.
enum class Coupling { as_printed_60, as_derived_59 };

struct CompositeCheck {
  std::string law, observer;
  Coupling coupling = Coupling::as_printed_60;
  std::vector<std::complex<double>> poles;  // eigenvalues of the composite A
  bool hurwitz = false;
  double q = 1.0;  // Q = q I
  double lambda_max_P = 0.0, lambda_min_P = 0.0;
  double lyapunov_residual = 0.0;  // max |A^T P + P A + Q|, relative to q
  double gamma_bound = 0.0;        // lambda_min(Q) / (2 lambda_max(P))
};

// gamma(t) = |delta(t)| / |e_obs(t)| along the run (empty when the diagram has no
// two_link_arm plant or the run fails; `failure` says why).
struct GammaEstimate {
  std::string plant, observer;
  std::vector<double> times, gamma;
  double largest = 0.0, at = 0.0;
  std::string failure;
};

struct StabilityReport {
  std::vector<EstimatorCheck> estimators;
  std::vector<CompositeCheck> composites;
  std::vector<GammaEstimate> gammas;  // one per observer
  nlohmann::json to_json() const;
  std::string to_text() const;
};

// The composite matrix A of (63) for diagonal gains K1, K2 and observer gains h1, h2.
Eigen::MatrixXd composite_matrix(const Eigen::VectorXd& K1, const Eigen::VectorXd& K2, double h1, double h2,
                                 Coupling coupling = Coupling::as_printed_60);

// Checks every uncertainty_estimator_45 block, and the composite system of every pair of
// an NMPC or feedback-linearization law and a high-gain observer in the diagram.
// With `settings` and `times` (in (t_start, t_final]) it also estimates gamma on the run.
StabilityReport stability_report(const CompiledDiagram& d, double q = 1.0);
StabilityReport stability_report(const CompiledDiagram& d, double q, const SimulationSettings& settings,
                                 const std::vector<double>& times);

}  // namespace blocksim
