// The closed loop's Jacobian assembled from the blocks' partial derivatives: every block
// that gives its own against central differences of its calc functions, every shipped
// diagram's assembled Jacobian against central differences of its right-hand side, the
// pattern exactly the structure, and KLU, dense and CVODE's differences agreeing on a run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <set>

#include "framework/solve/jacobian.hpp"
#include "framework/analysis/jacobian_check.hpp"
#include "framework/solve/simulator.hpp"
#include "test_support.hpp"

namespace blocksim {
namespace {
using namespace blocksim::testing;

// A chain of n second-order low-pass stages (state_space), natural frequencies from 1 to
// 1000 rad/s: stiff, and its Jacobian block-bidiagonal.
nlohmann::json chain(int n, double t_final = 2.0) {
  nlohmann::json blocks = nlohmann::json::array(), wires = nlohmann::json::array();
  blocks.push_back({{"name", "src"}, {"type", "sine"}, {"params", {{"amplitude", 1.0}, {"omega", 6.0}}}});
  for (int k = 0; k < n; ++k) {
    const double w = std::pow(1000.0, n > 1 ? double(k % 50) / 49.0 : 0.0), z = 0.7;
    blocks.push_back(
        {{"name", "s" + std::to_string(k)},
         {"type", "state_space"},
         {"params", {{"A", {{0.0, 1.0}, {-w * w, -2 * z * w}}}, {"B", {{0.0}, {w * w}}}, {"C", {{1.0, 0.0}}}}}});
    wires.push_back({{"from", k == 0 ? std::string("src.y") : "s" + std::to_string(k - 1) + ".y"},
                     {"to", "s" + std::to_string(k) + ".u"}});
  }
  return {{"name", "chain"},
          {"blocks", blocks},
          {"connections", wires},
          {"simulation", {{"t_final", t_final}, {"output_interval", t_final / 10}}},
          {"log", {"s" + std::to_string(n - 1) + ".y"}}};
}

Eigen::VectorXd random_vector(std::mt19937& rng, int n, double lo = -2.0, double hi = 2.0) {
  std::uniform_real_distribution<double> u(lo, hi);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

// One run's scratch of a block, for a Context built by hand.
struct Scratch {
  explicit Scratch(const Block& b) {
    for (int i = 0; i < b.num_scratch(); ++i) {
      owned.push_back(b.make_scratch(i));
      ptrs.push_back(owned.back().get());
    }
  }
  std::vector<std::unique_ptr<ScratchBase>> owned;
  std::vector<ScratchBase*> ptrs;
};

// Blocks built with parameters that exercise their parts (matrix gains, feedthrough D,
// a saturation with and without events, several inputs).
struct Case {
  std::string type;
  nlohmann::json params;
  double tolerance = 1e-8;  // against central differences, relative to each row's scale
};
const Case kCases[] = {
    {"integrator", {{"size", 3}}},
    {"gain", {{"k", 2.5}, {"size", 2}}},
    {"gain", {{"k", {{1.0, -2.0, 0.5}, {0.0, 3.0, 1.0}}}}},
    {"sum", {{"signs", "+-+"}, {"size", 2}}},
    {"mux", {{"sizes", {2, 1, 3}}}},
    {"demux", {{"sizes", {1, 3, 2}}}},
    {"state_space",
     {{"A", {{-1.0, 2.0}, {-3.0, -4.0}}}, {"B", {{1.0, 0.0}, {0.5, 2.0}}}, {"C", {{1.0, -1.0}}}, {"D", {{0.0, 0.7}}}}},
    {"state_space", {{"A", {{-1.0}}}, {"B", {{1.0}}}, {"C", {{2.0}}}}},
    {"saturation", {{"lower", -0.5}, {"upper", 0.8}, {"size", 4}, {"zero_crossings", false}}},
    {"saturation", {{"lower", -0.5}, {"upper", 0.8}, {"size", 4}}},
    {"lookup_1d", {{"x", {-2.0, -0.3, 0.1, 0.6, 1.5}}, {"y", {1.0, -1.0, 0.5, 2.0, 1.5}}, {"size", 4}}},
    {"lookup_1d",
     {{"x", {-2.0, -0.3, 0.1, 0.6, 1.5}},
      {"y", {1.0, -1.0, 0.5, 2.0, 1.5}},
      {"interpolation", "pchip"},
      {"extrapolation", "linear"},
      {"size", 4}},
     1e-6},  // a cubic piece: the central differences' own error (h^2 f''' / 6) is about 1e-7
    {"lookup_1d",
     {{"x", {-2.0, -0.3, 0.1, 0.6, 1.5}},
      {"y", {1.0, -1.0, 0.5, 2.0, 1.5}},
      {"interpolation", "spline"},
      {"extrapolation", "linear"},
      {"size", 4}},
     1e-6},
    {"lookup_1d",
     {{"x", {-0.4, 0.3}}, {"y", {1.0, -1.0}}, {"extrapolation", "linear"}, {"size", 3}, {"breakpoint_events", false}}},
    {"lookup_2d",
     {{"x", {-1.0, -0.2, 0.5}}, {"y", {-0.5, 0.3}}, {"z", {{1.0, -1.0}, {0.5, 2.0}, {1.5, -0.7}}}, {"size", 3}}},
    {"lookup_2d",
     {{"x", {-0.3, 0.2}},
      {"y", {-0.1, 0.4, 0.6}},
      {"z", {{1.0, -1.0, 0.2}, {0.5, 2.0, 3.0}}},
      {"extrapolation", "linear"},
      {"size", 3},
      {"breakpoint_events", false}}},
    {"from_file",
     {{"data",
       {{"type", "csv"},
        {"file", BLOCKSIM_SOURCE_DIR "/diagrams/data/disturbance_measured.csv"},
        {"columns", {"d1", "d2"}}}}}},
    {"transport_delay", {{"delay", 0.5}, {"size", 2}}},
    {"constant", {{"value", {1.0, 2.0}}}},
    {"ramp", {{"slope", {1.0, -2.0}}}},
    {"pulse", {{"amplitude", 3.0}}},
    {"chirp", {}},
    {"clock", {}},
    {"relay", {{"size", 3}, {"on_value", {1.0, 2.0, 3.0}}}},
    {"switch", {{"size", 2}, {"threshold", 0.1}}},
    {"abs", {{"size", 3}}},
    {"product", {{"ops", "*/*"}, {"size", 2}}, 1e-6},  // 1 / u2 near u2 = 0: the differences' own error
    {"product", {{"ops", "**"}, {"size", 3}}},
    {"sign", {{"size", 2}}},
    {"dead_zone", {{"lower", {-0.5, 0.2}}, {"upper", {0.5, 0.9}}}},
    {"min_max", {{"inputs", 3}, {"size", 2}}},
    {"min_max", {{"function", "min"}, {"inputs", 1}, {"size", 4}}},
    {"selector", {{"indices", {2, 0, 2}}, {"size", 3}}},
    {"rate_limiter", {{"rising", 2.0}, {"falling", -1.0}, {"time_constant", 0.1}, {"size", 2}}},
    {"backlash", {{"width", {0.4, 1.0}}, {"time_constant", 0.1}}},
    {"sine", {}},
    {"step", {}},
    {"piecewise_constant", {}},
    {"reference", {{"kind", "quintic"}}},
    // Discrete blocks between hits: held outputs of their own states, nothing moves.
    {"zero_order_hold", {{"sample_time", 0.1}, {"size", 2}}},
    {"unit_delay", {{"sample_time", {0.1, 0.05}}, {"initial", {1.0, 2.0}}}},
    {"discrete_integrator", {{"sample_time", 0.1}, {"method", "trapezoidal"}, {"size", 2}}},
    {"discrete_state_space",
     {{"A", {{0.9, 0.1}, {0.0, 0.8}}},
      {"B", {{0.0}, {1.0}}},
      {"C", {{1.0, 0.0}}},
      {"D", {{0.5}}},
      {"sample_time", 0.01}}},
    {"discrete_transfer_function", {{"num", {0.5, 0.2}}, {"den", {1.0, -0.3, 0.1}}, {"sample_time", 0.1}}},
    {"discrete_pid", {{"Kp", 2.0}, {"Ki", 1.0}, {"Kd", 0.3}, {"upper", 0.5}, {"size", 2}, {"sample_time", 0.1}}},
    {"band_limited_noise", {{"sample_time", 0.1}, {"size", 2}}},
    // Continuous control blocks.
    {"transfer_function", {{"num", {1.0, 2.0, 3.0}}, {"den", {2.0, 1.0, 4.0}}}},
    {"pid", {{"Kp", 2.0}, {"Ki", 1.5}, {"Kd", 0.3}, {"N", 20.0}, {"size", 2}}},
    {"pid", {{"Kp", 2.0}, {"Ki", 1.5}, {"Kd", 0.3}, {"lower", -0.2}, {"upper", 0.2}, {"size", 3}}},
    {"quantizer", {{"interval", 0.1}, {"size", 2}}},
    {"quantizer", {{"interval", 0.1}, {"size", 2}, {"zero_crossings", false}}},
    // The paper's blocks: the arm (friction laws, mismatched parameters), observer, laws
    // and estimators; a stick-slip arm's modes are those update_modes picks below.
    {"two_link_arm", {}},
    {"two_link_arm", {{"m2", 7.5}, {"I2", 0.6}, {"Fc", {1.0, 2.0}}, {"Fv", {0.5, 0.3}}}},
    {"two_link_arm", {{"friction", "tanh"}, {"Fc", 1.0}, {"Fv", 0.2}, {"v_eps", 0.5}}},
    {"two_link_arm", {{"friction", "sign"}, {"Fc", 1.0}, {"Fv", 0.2}}},
    {"rigid_arm", {}},  // the two-link model: analytic; a URDF model is differenced by the engine
    {"rigid_arm", {{"model", {{"type", "two_link"}, {"m2", 7.5}}}, {"Fc", {1.0, 2.0}}, {"Fv", {0.5, 0.3}}}},
    {"rigid_arm", {{"friction", "tanh"}, {"Fc", 1.0}, {"Fv", 0.2}, {"v_eps", 0.5}}},
    {"high_gain_observer", {}},
    {"high_gain_observer", {{"eps", 0.01}, {"gamma1", 2.0}, {"gamma2", 1.0}, {"model", {{"m2", 6.0}}}}},
    {"nmpc_law", {}},
    {"nmpc_law", {{"tau_r", 0.1}, {"K2", {0.0, 7.0}}}},
    {"feedback_linearization_law", {{"K1", {400.0, 300.0}}, {"K2", 40.0}}},
    // R = 0: the Hessian is D0^-1 Pi3 D0^-1, condition number cond(D0)^2 cond(Pi3), and
    // the differences lose two more digits to it (the next test checks it exactly).
    {"nmpc_general_law", {}, 1e-7},
    {"nmpc_general_law", {{"Q", {{2.0, 0.5}, {0.5, 1.0}}}, {"R", 0.01}, {"tau_r", 0.05}, {"tau_u", 0.02}}},
    {"uncertainty_estimator_45", {}},
    {"uncertainty_estimator_45", {{"Q", 1.0}, {"tau_r", 0.1}, {"Gamma", {{2.0, 0.3}, {0.3, 1.0}}}}},
    {"uncertainty_estimator_49", {}},
    {"uncertainty_estimator_49", {{"L", {10.0, 20.0}}, {"tau_r", 0.01}}},
    {"uncertainty_estimator_49", {{"gain", "inertia"}, {"L", {10.0, 20.0}}, {"tau_r", 0.01}}},
    {"sliding_mass", {}},
    {"sliding_mass", {{"m", 2.0}, {"Fc", 1.0}, {"Fv", 0.3}}},
    {"sliding_mass", {{"friction", "tanh"}, {"Fc", 1.0}, {"v_eps", 0.5}}},
};

TEST(BlockJacobians, AnalyticPartsMatchCentralDifferences) {
  std::mt19937 rng(7);
  for (const Case& c : kCases) {
    const BlockPtr b = registry().create(c.type, c.params);
    ASSERT_TRUE(b->has_jacobian()) << c.type;
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::VectorXd x = random_vector(rng, b->num_states());
      std::vector<Eigen::VectorXd> u;
      for (int i = 0; i < b->num_inputs(); ++i) u.push_back(random_vector(rng, b->input_port(i).size));
      Eigen::VectorXi modes = b->initial_modes();
      // A saturation with events: the modes as update_modes picks them for these inputs.
      if (b->num_modes() > 0) {
        std::vector<InputSlot> slots;
        for (auto& v : u) slots.push_back({v.data(), static_cast<int>(v.size())});
        Scratch scratch(*b);
        const Context ctx(0.3, x.data(), b->num_states(), slots.data(), modes.data(), b->num_modes(),
                          scratch.ptrs.data());
        std::vector<int> none(static_cast<std::size_t>(b->num_zero_crossings()), 0);
        Eigen::VectorXd xs = x;
        b->update_modes(ctx, none.data(), modes, xs);
      }
      const BlockJacobianCheck r = check_block_jacobian(*b, 0.3, x, u, modes);
      EXPECT_LT(r.max_error, c.tolerance) << c.type << " " << c.params.dump() << ": " << r.worst_part;
    }
  }
}

// A block's partial derivatives at (x, u, modes), as calc_jacobian fills them.
struct Partials {
  Partials(const Block& b, const Eigen::VectorXd& x, std::vector<Eigen::VectorXd> u, Eigen::VectorXi modes)
      : layout(b, true), vals(static_cast<std::size_t>(layout.total), 0.0) {
    Scratch scratch(b);
    std::vector<InputSlot> slots;
    for (auto& v : u) slots.push_back({v.data(), static_cast<int>(v.size())});
    Eigen::VectorXd xs = x;
    const Context ctx(0.0, xs.data(), static_cast<int>(xs.size()), slots.data(), modes.data(),
                      static_cast<int>(modes.size()), scratch.ptrs.data());
    b.calc_jacobian(ctx, BlockJacobian(layout, vals.data()));
  }
  Eigen::MatrixXd dense(const JacobianPart& p) { return BlockJacobian(layout, vals.data()).matrix(p); }
  JacobianLayout layout;
  std::vector<double> vals;
};

// With R = 0 and Q = I the general law (34) is law (30) (Pi3^-1 Pi2^T = [K1, K2]): the two
// blocks' derivatives agree, with no differences involved.
TEST(BlockJacobians, TheGeneralLawWithoutControlWeightHasTheDerivativesOfLaw30) {
  std::mt19937 rng(3);
  for (double tau : {1e-3, 0.05}) {
    const BlockPtr general = registry().create("nmpc_general_law", {{"tau_r", tau}, {"R", 0.0}});
    const BlockPtr law = registry().create("nmpc_law", {{"tau_r", tau}});
    ASSERT_EQ(general->num_inputs(), law->num_inputs());
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<Eigen::VectorXd> u;
      for (int i = 0; i < law->num_inputs(); ++i) u.push_back(random_vector(rng, 2));
      Partials a(*general, {}, u, {}), b(*law, {}, u, {});
      for (int i = 0; i < law->num_inputs(); ++i) {
        const Eigen::MatrixXd ga = a.dense(JacobianPart::dy_du(0, i)), lb = b.dense(JacobianPart::dy_du(0, i));
        EXPECT_LT((ga - lb).norm(), 1e-9 * std::max(1.0, lb.norm())) << law->input_port(i).name << "\n"
                                                                     << ga << "\n"
                                                                     << lb;
      }
    }
  }
}

// A stuck joint (stick-slip mode 0) is held: its rows are zero, and the free joint's
// derivatives are those of the reduced system, as differences under the same modes say.
TEST(BlockJacobians, AStuckJointHasZeroRowsAndTheFreeOneMatchesDifferences) {
  const BlockPtr arm = registry().create("two_link_arm", {{"Fc", {1e3, 0.5}}, {"Fv", {0.2, 0.1}}});
  const Eigen::Vector4d x(0.3, -0.4, 0.0, 0.7);
  const std::vector<Eigen::VectorXd> u = {Eigen::Vector2d(5.0, -3.0), Eigen::Vector2d(0.5, 0.2)};
  const Eigen::Vector2i modes(0, 1);
  const BlockJacobianCheck r = check_block_jacobian(*arm, 0.0, x, u, modes);
  EXPECT_LT(r.max_error, 1e-8) << r.worst_part;
  // The same point sliding gives other derivatives: the modes matter.
  const Eigen::MatrixXd stuck = Partials(*arm, x, u, modes).dense(JacobianPart::dxdot_dx());
  const Eigen::MatrixXd sliding = Partials(*arm, x, u, Eigen::Vector2i(1, 1)).dense(JacobianPart::dxdot_dx());
  EXPECT_EQ(stuck.row(0).norm(), 0.0);
  EXPECT_EQ(stuck.row(2).norm(), 0.0);
  EXPECT_GT(sliding.row(2).norm(), 0.0);
  EXPECT_GT((stuck.row(3) - sliding.row(3)).norm(), 1e-3 * sliding.row(3).norm());
}

// Every block type the library ships either gives its partial derivatives or is listed
// here as differenced by the engine (on its own states and inputs).
TEST(BlockJacobians, EveryTypeIsAnalyticOrKnownToBeDifferenced) {
  // expression and ode blocks give theirs when the diagram writes them ("jacobian").
  const std::set<std::string> differenced = {"expression", "ode", "uncertainty_estimator_46", "variable_delay"};
  for (const BlockType* t : registry().types()) {
    // ... and is checked against differences: here, or by the EquationJacobian tests.
    const bool here =
        std::any_of(std::begin(kCases), std::end(kCases), [&](const Case& c) { return c.type == t->name; });
    EXPECT_TRUE(here || differenced.count(t->name)) << t->name << " has no case in BlockJacobians.AnalyticParts...";
    BlockPtr b;
    try {
      b = registry().create(t->name, {});
    } catch (const std::exception&) {
      continue;  // needs parameters (covered by the diagrams below)
    }
    if (differenced.count(t->name)) continue;
    EXPECT_TRUE(b->has_jacobian()) << t->name << " neither gives its partial derivatives nor is listed";
  }
}

// The assembled Jacobian of every shipped diagram, at the start, the middle and the end
// of its run, against central differences of the whole right-hand side.
TEST(DiagramJacobians, EveryShippedDiagramMatchesCentralDifferencesAlongItsRun) {
  namespace fs = std::filesystem;
  int checked = 0, analytic = 0;
  for (const std::string dir : {"diagrams", "diagrams/stiff"})
    for (const auto& e : fs::directory_iterator(source_path(dir))) {
      if (e.path().extension() != ".json") continue;
      const LoadedDiagram d = load_diagram(e.path().string(), registry(), source_tree_includes());
      SimulationSettings s = d.spec.simulation;
      // Long stiff runs: the first decades are where the Jacobian changes most.
      if (s.t_final > 10 * std::max(1.0, s.t_start)) s.t_final = 10;
      // The literal wiring of (45) diverges by t = 0.2 (README, "Figure 5"): check the part
      // of its run that exists.
      if (e.path().filename() == "fig5_nmpc_estimator45_literal.json") s.t_final = 0.15;
      const auto points = check_jacobian_along_run(*d.diagram, s, 3, 3);
      RunContext probe(*d.diagram);
      probe.reset();
      const bool all_analytic = probe.jacobian_assembler().differenced_blocks().empty();
      // A URDF arm's blocks are differenced (KDL gives no derivatives); on the UR5 the wrist's
      // acceleration (inertia 1e-4 kg m^2) curves so strongly in the upper joints that the
      // forward differences lose another digit.
      const bool urdf = d.spec.sources.end() != std::find_if(d.spec.sources.begin(), d.spec.sources.end(),
                                                             [](const SourceFile& f) { return f.role == "urdf"; });
      for (const auto& p : points) {
        // Forward differences of blocks without their own derivatives are good to ~1e-6
        // of a row's largest entry; analytic ones to central differences' ~1e-10.
        EXPECT_LT(p.max_error, all_analytic ? 1e-8 : (urdf ? 1e-3 : 1e-4))
            << e.path().filename() << " at t = " << p.t << ": worst d("
            << (p.worst.empty() ? "" : d.diagram->describe_state(p.worst[0].row)) << ")/d("
            << (p.worst.empty() ? "" : d.diagram->describe_state(p.worst[0].col)) << ")";
        EXPECT_EQ(p.outside_pattern, 0) << e.path().filename() << " at t = " << p.t;
      }
      ++checked;
      analytic += all_analytic;
    }
  EXPECT_GE(checked, 16);
  EXPECT_GE(analytic, 11);  // every diagram of the paper's blocks, and robertson
}

// The pattern is the structure, no more: stage k's states depend on their own and on
// stage k-1's first state only.
TEST(DiagramJacobians, ChainPatternIsExactlyItsStructure) {
  const int n = 40;
  const LoadedDiagram d = load_text(chain(n).dump());
  RunContext ctx(*d.diagram);
  const SparsePattern& p = ctx.jacobian_pattern();
  ASSERT_EQ(p.n, 2 * n);
  // Each stage: its 2x2 A (x1' = x2: the diagonal of row 0 is kept though zero, CVODE
  // needs it) and row 1's entry on the previous stage's position: 4 + 1 per stage after
  // the first.
  EXPECT_EQ(p.nnz(), 4L * n + (n - 1));
  for (int k = 1; k < n; ++k) {
    // Column 2(k-1) (stage k-1's position) holds rows 2(k-1), 2(k-1)+1 and 2k+1.
    const int c = 2 * (k - 1);
    std::vector<int> rows(p.rowidx.begin() + p.colptr[c], p.rowidx.begin() + p.colptr[c + 1]);
    EXPECT_EQ(rows, (std::vector<int>{c, c + 1, 2 * k + 1})) << "column " << c;
  }
  Eigen::VectorXd x(p.n);
  std::mt19937 rng(3);
  x = random_vector(rng, p.n);
  const JacobianComparison c = compare_jacobian(ctx, 0.2, x);
  EXPECT_LT(c.max_error, 1e-8);
  EXPECT_EQ(c.outside_pattern, 0);
}

// KLU (chosen automatically from 100 states), the dense solver and CVODE's differences
// solve the same problem: the same solution to the tolerance, and the statistics say which
// solver ran.
TEST(DiagramJacobians, KluDenseAndDifferencesAgreeOnAStiffChain) {
  nlohmann::json j = chain(150);
  j["simulation"]["rtol"] = 1e-8;
  j["simulation"]["atol"] = 1e-10;
  const auto klu = run_json(j);
  j["simulation"]["linear_solver"] = "dense";
  const auto dense = run_json(j);
  j["simulation"]["jacobian"] = "dq";
  const auto dq = run_json(j);
  ASSERT_TRUE(klu.complete && dense.complete && dq.complete) << klu.failure << dense.failure << dq.failure;
  EXPECT_EQ(klu.stats.linear_solver, "klu");
  EXPECT_EQ(klu.stats.jacobian, "analytic");
  EXPECT_EQ(dense.stats.linear_solver, "dense");
  EXPECT_EQ(dq.stats.jacobian, "dq");
  EXPECT_EQ(klu.stats.rhs_evals_jac, 0) << "no right-hand side is spent on the assembled Jacobian";
  EXPECT_GT(dq.stats.rhs_evals_jac, 300 * dq.stats.jac_evals / 2) << "CVODE differences one RHS per state";
  // The same Jacobian up to rounding: KLU and dense take the same steps.
  EXPECT_NEAR(double(klu.stats.steps), double(dense.stats.steps), 0.02 * double(dense.stats.steps));
  for (std::size_t k = 0; k < klu.rows(); ++k) {
    EXPECT_NEAR(klu.at(k, 0), dense.at(k, 0), 1e-6) << k;
    EXPECT_NEAR(klu.at(k, 0), dq.at(k, 0), 1e-6) << k;
  }
}

TEST(DiagramJacobians, SmallDiagramsKeepTheDenseSolverAndBadOptionsAreNamed) {
  const auto r = run_json(read_json("diagrams/fig5_nmpc_estimator49.json"));
  ASSERT_TRUE(r.complete) << r.failure;
  EXPECT_EQ(r.stats.linear_solver, "dense");
  EXPECT_EQ(r.stats.jacobian, "analytic");
  Diagnostics p = problems(R"({"name": "x", "blocks": [{"name": "i", "type": "integrator"}], "connections": [],
                              "simulation": {"jacobian": "exact", "linear_solver": "lu"}})");
  EXPECT_TRUE(has_problem(p, "/simulation/jacobian", "unknown jacobian \"exact\" (known: analytic, dq)")) << dump(p);
  EXPECT_TRUE(has_problem(p, "/simulation/linear_solver", "(known: auto, dense, klu)")) << dump(p);
  p = problems(R"({"name": "x", "blocks": [{"name": "i", "type": "integrator"}], "connections": [],
                   "simulation": {"jacobian": "dq", "linear_solver": "klu"}})");
  EXPECT_TRUE(has_problem(p, "/simulation/linear_solver", "klu needs jacobian analytic")) << dump(p);
}

}  // namespace
}  // namespace blocksim
