// Simulation and solver settings: the diagram's "simulation" object, overridable from the
// command line. One validation routine serves both, so a bad value gets the same message
// wherever it came from.
#pragma once

#include <nlohmann/json.hpp>

#include <memory>
#include <limits>
#include <string>
#include <vector>

#include "framework/core/diagnostics.hpp"
#include "framework/solve/saved_state.hpp"

namespace blocksim {

struct SolverSettings {
  std::string method = "bdf";  // bdf | adams | dirk | erk | rk4 | euler
  // ARKODE's Butcher table for dirk / erk ("ESDIRK436L2SA_6_3_4", "KVAERNO_4_2_3",
  // "DORMAND_PRINCE_7_4_5", ...; "ARKODE_" may be omitted); empty: the default one.
  std::string table;
  double rtol = 1e-6;
  double atol = 1e-8;
  double max_step = 0.0;      // 0: no limit
  double initial_step = 0.0;  // 0: the solver chooses
  long max_steps = 0;         // internal steps allowed in the whole run (CVODE methods); 0: automatic
  double dt = 1e-4;           // fixed-step methods
  // Fixed-step methods: the steps lie on grid_origin + k dt (NaN: the run's start), a
  // segment starting between grid points takes a short step to the next one. A continued
  // run takes its first run's grid, so that it steps where the one-shot run did.
  double grid_origin = std::numeric_limits<double>::quiet_NaN();
  // Where the run ends, set when the run starts: a fixed-step run's last step keeps the
  // grid's length when it lands within rounding of t_final (a breakpoint gets no such step:
  // the right-hand side is not evaluated past one).
  double run_end = std::numeric_limits<double>::quiet_NaN();
  // Set when the run starts where another run stepped through (a continued run, its start
  // no breakpoint): the first step starts from the grid time within rounding of it, on
  // either side, as the other run's did. Restarts at breakpoints start after them.
  bool resume_on_grid = false;
  // Absolute tolerance per state (CVODE methods), from SimulationSettings::state_atol and
  // the diagram's layout when the run starts; empty: atol for every state.
  std::vector<double> atol_per_state;
  // BDF's Newton matrix: "analytic" assembles the Jacobian from the blocks' partial
  // derivatives (blocks without them are differenced on their own states and inputs);
  // "dq" lets CVODE difference the whole system (one right-hand side per state).
  std::string jacobian = "analytic";
  // "dense", "klu" (sparse, SuiteSparse's KLU; needs the analytic Jacobian) or "auto":
  // KLU from kAutoSparseStates states when the Jacobian's density is at most
  // kAutoSparseDensity, dense otherwise.
  std::string linear_solver = "auto";
  static constexpr int kAutoSparseStates = 100;
  static constexpr double kAutoSparseDensity = 0.1;
  // Tuning of the variable-step solvers; 0 / false leave SUNDIALS' defaults.
  int max_order = 0;                       // bdf: 1..5 (default 5), adams: 1..12 (default 12)
  bool stability_limit_detection = false;  // bdf: CVODE's BDF stability-limit detection
  int max_nonlinear_iters = 0;             // bdf, adams, dirk: per nonlinear solve (default 3)
  double nonlinear_conv_coef = 0.0;        // bdf, adams, dirk: safety factor of the test (default 0.1)
  int max_error_test_fails = 0;            // bdf, adams, dirk, erk: per step (default 7)
  int predictor = 0;                       // dirk: ARKODE's predictor 0 (trivial) .. 3 (cutoff)
  // Time the right-hand side, the Jacobian and the linear solver (SolverStats::time_*):
  // two clock reads per call, so off by default.
  bool profile = false;

  bool is_fixed_step() const { return method == "rk4" || method == "euler"; }
  // These settings for another method: what applies only to this one (table, max_order,
  // stability_limit_detection, predictor) back to the defaults, the rest kept.
  SolverSettings for_method(const std::string& m) const;
  nlohmann::json to_json() const;
};

struct SimulationSettings {
  double t_start = 0.0;
  double t_final = 10.0;
  double output_interval = 0.0;  // 0: (t_final - t_start) / 1000
  // Rows at these instants instead of a uniform grid (strictly increasing, in
  // (t_start, t_final]; t_start and t_final get rows anyway). The diagram writes a list, a
  // log-spaced {"log_from": a, "to": b, "per_decade": n} or a linear {"from", "to", "num"}.
  std::vector<double> output_times;
  // Absolute tolerances of chosen blocks' states, {"block": atol or [one per state]}: the
  // others keep atol. (Robertson's kinetics needs 1e-14 on a species of size 1e-5.)
  std::vector<std::pair<std::string, std::vector<double>>> state_atol;
  // A run whose state leaves [-state_limit, state_limit] is stopped as diverging (checked
  // at every output time): an unstable loop fails fast instead of crawling on tiny steps.
  double state_limit = 1e10;
  // Zeno guard: more than zeno_events state events within zeno_window seconds stop the run.
  long zeno_events = 200;
  double zeno_window = 1e-6;
  SolverSettings solver;
  // Where the run starts instead of the blocks' initial states and modes (a saved state:
  // `--initial-state`, `--continue`); null: the diagram's own. t_start is not taken from it.
  std::shared_ptr<const SavedState> start;

  // max_steps, or when it is 0 (the default) 1e5 per second of simulated time, at least 5e5
  // and at most 2e7:
  // generous for smooth runs of any length (a stiff loop with a fast observer takes a few
  // hundred per second with BDF), and a run whose steps collapse (an unhandled switch
  // chattering) stops in seconds.
  long effective_max_steps() const {
    if (solver.max_steps > 0) return solver.max_steps;
    const double automatic = 1e5 * (t_final - t_start);
    // At most 2e7: a run over ten decades of time (Robertson's kinetics to 4e10 s) with a
    // non-stiff method would otherwise crawl for hours before giving up.
    return automatic > 5e5 ? (automatic < 2e7 ? static_cast<long>(automatic) : 20'000'000L) : 500'000L;
  }
  double effective_output_interval() const {
    return output_interval > 0 ? output_interval : (t_final - t_start) / 1000.0;
  }
};

// A published (or independently computed) solution at one instant: the diagram's
// "reference", {"t": 321.8122, "values": {"hires.y": [...]}, "source": "..."}. `blocksim
// compare` reports each run's significant correct digits against it.
struct ReferenceSolution {
  double t = 0.0;
  std::vector<std::pair<std::string, std::vector<double>>> values;  // "block.port" -> elements
  std::string source;
  bool given() const { return !values.empty(); }
};
// Reads "reference" at `path`, reporting what is wrong.
ReferenceSolution read_reference_solution(const nlohmann::json& j, const std::string& path, Diagnostics& diags);

// The simulation settings that choose and tune the solver (what a `blocksim compare`
// configuration may set).
inline constexpr const char* kSolverSettingKeys[] = {"rtol",
                                                     "atol",
                                                     "max_step",
                                                     "initial_step",
                                                     "max_steps",
                                                     "dt",
                                                     "jacobian",
                                                     "linear_solver",
                                                     "table",
                                                     "max_order",
                                                     "stability_limit_detection",
                                                     "max_nonlinear_iters",
                                                     "nonlinear_conv_coef",
                                                     "max_error_test_fails",
                                                     "predictor",
                                                     "profile"};

inline constexpr const char* kSolverMethods[] = {"bdf", "adams", "dirk", "erk", "rk4", "euler"};
// ARKODE's tables with an embedded error estimate (adaptive steps), by method.
inline constexpr const char* kDirkTables[] = {"SDIRK_2_1_2",
                                              "BILLINGTON_3_3_2",
                                              "TRBDF2_3_3_2",
                                              "KVAERNO_4_2_3",
                                              "ARK324L2SA_DIRK_4_2_3",
                                              "CASH_5_2_4",
                                              "CASH_5_3_4",
                                              "SDIRK_5_3_4",
                                              "KVAERNO_5_3_4",
                                              "ARK436L2SA_DIRK_6_3_4",
                                              "KVAERNO_7_4_5",
                                              "ARK548L2SA_DIRK_8_4_5",
                                              "ARK437L2SA_DIRK_7_3_4",
                                              "ARK548L2SAb_DIRK_8_4_5",
                                              "ESDIRK324L2SA_4_2_3",
                                              "ESDIRK325L2SA_5_2_3",
                                              "ESDIRK32I5L2SA_5_2_3",
                                              "ESDIRK436L2SA_6_3_4",
                                              "ESDIRK43I6L2SA_6_3_4",
                                              "QESDIRK436L2SA_6_3_4",
                                              "ESDIRK437L2SA_7_3_4",
                                              "ESDIRK547L2SA_7_4_5",
                                              "ESDIRK547L2SA2_7_4_5"};
inline constexpr const char* kErkTables[] = {"HEUN_EULER_2_1_2",     "BOGACKI_SHAMPINE_4_2_3", "ARK324L2SA_ERK_4_2_3",
                                             "ZONNEVELD_5_3_4",      "ARK436L2SA_ERK_6_3_4",   "SAYFY_ABURUB_6_3_4",
                                             "CASH_KARP_6_4_5",      "FEHLBERG_6_4_5",         "DORMAND_PRINCE_7_4_5",
                                             "ARK548L2SA_ERK_8_4_5", "VERNER_8_5_6",           "FEHLBERG_13_7_8",
                                             "ARK437L2SA_ERK_7_3_4", "ARK548L2SAb_ERK_8_4_5"};

// `s` with the absolute tolerance `atol`: state_atol scales by the same factor, so a
// tighter run (a compare reference, --atol) is tighter on every state.
void set_atol(SimulationSettings& s, double atol);

// Reads the "simulation" object at `path` ("/simulation"), reporting every bad field.
SimulationSettings read_simulation_settings(const nlohmann::json& j, const std::string& path, Diagnostics& diags);
// The inverse: a "simulation" object that read_simulation_settings reads back to `s`
// (every setting written; the output interval as the one the run uses).
nlohmann::json simulation_settings_json(const SimulationSettings& s);
// Checks ranges and consistency (rtol > 0, t_final > t_start, ...). `path` prefixes the
// JSON paths ("/simulation"); `what` says where the values came from, for messages.
void check_simulation_settings(const SimulationSettings& s, const std::string& path, Diagnostics& diags);

}  // namespace blocksim
