// Stiffness analysis of a diagram: the closed loop's Jacobian at points along a reference
// run (central differences of the engine's right-hand side, modes as they are at that
// time), its eigenvalues (Eigen), the spectral radius, the stiffness ratio, and the
// largest step for which explicit Euler and classical RK4 are stable.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <complex>
#include <string>
#include <vector>

#include "framework/solve/compiled_diagram.hpp"
#include "framework/solve/run_context.hpp"
#include "framework/solve/settings.hpp"

namespace blocksim {

using Eigenvalues = std::vector<std::complex<double>>;

// df/dx at (t, x) by central differences (step sqrt(eps)-scaled per state).
Eigen::MatrixXd finite_difference_jacobian(RunContext& d, double t, const Eigen::VectorXd& x);
Eigenvalues eigenvalues_of(const Eigen::MatrixXd& J);

// Largest h with |1 + h lambda| <= 1 for every lambda: 2 |Re| / |lambda|^2 minimised over
// the eigenvalues in the left half-plane; 0 when one lies on the imaginary axis (Euler is
// unstable there at every step); infinity when none limits it. Eigenvalues whose size is
// below `negligible` (times the spectral radius) are taken as zero.
double euler_max_stable_step(const Eigenvalues& ev, double negligible = 1e-9);
// The same for classical RK4, |1 + z + z^2/2 + z^3/6 + z^4/24| <= 1, found along each
// eigenvalue's ray by a scan and bisection.
double rk4_max_stable_step(const Eigenvalues& ev, double negligible = 1e-9);

// One mode of the linearised closed loop: an eigenvalue (of a complex pair, the one with
// Im > 0 stands for both), its damping ratio -Re/|lambda|, natural frequency |lambda| and time
// constant -1/Re, and the blocks whose states take part in it, with their share of the
// participation factors |v_k w_k| (v, w the right and left eigenvectors), largest first.
struct Mode {
  std::complex<double> eigenvalue;
  bool pair = false;                                                   // stands for eigenvalue and its conjugate
  double damping = 0.0, natural_frequency = 0.0, time_constant = 0.0;  // time_constant: inf if Re >= 0
  std::vector<std::pair<std::string, double>> blocks;                  // block name, share in [0, 1]
};

// The modes of J (eigenvalues largest first) with each state's owning block (owner[k] for
// state k): the participation of each block in each mode.
std::vector<Mode> modes_of(const Eigen::MatrixXd& J, const std::vector<std::string>& owner);
// A mode as JSON: eigenvalue [re, im], conjugate_pair, damping_ratio, natural_frequency,
// time_constant (null when it does not decay), blocks [{block, participation}].
nlohmann::json modes_json(const std::vector<Mode>& modes);
// The modes as a text table: eigenvalue, damping, natural frequency, time constant, blocks.
std::string modes_table(const std::vector<Mode>& modes);

struct StiffnessPoint {
  double t = 0.0;
  Eigenvalues eigenvalues;
  std::vector<Mode> modes;
  double spectral_radius = 0.0;
  double stiffness_ratio = 1.0;  // max |Re| / min |Re| over the decaying modes
  int unstable = 0;              // eigenvalues with Re > 0
  double euler_step = 0.0, rk4_step = 0.0;
};

struct StiffnessReport {
  std::vector<StiffnessPoint> points;
  double spectral_radius = 0.0, stiffness_ratio = 1.0;
  double euler_step = 0.0, rk4_step = 0.0;  // smallest over the points
  double span = 0.0;                        // t_final - t_start of the run
  double stiffness_index = 0.0;             // spectral radius * span
  // Stiff: stiffness ratio >= kRatio, or the fastest mode is >= kIndex times faster than
  // the run is long (an explicit method would need >= 1e4 steps for stability alone).
  static constexpr double kRatio = 1e3, kIndex = 1e4;
  bool stiff = false;  // (false, and meaningless, without points)
  // Which side of each threshold decided it: "spectral radius x run length 5e4 >= 1e4".
  std::string verdict() const;
  std::string failure;  // a reference run that did not reach a point
  nlohmann::json to_json() const;
  std::string to_text() const;
};

StiffnessPoint analyse_point(RunContext& d, double t, const Eigen::VectorXd& x);
// Integrates with `reference` settings up to each time and analyses the state there.
StiffnessReport stiffness_report(const CompiledDiagram& diagram, const SimulationSettings& reference,
                                 const std::vector<double>& times);
// Default analysis times: a few points spread over the run (after its start).
std::vector<double> default_stiffness_times(const SimulationSettings& s);

}  // namespace blocksim
