// blocksim linearize: A, B, C, D of linear diagrams are their own matrices; a PD loop's
// are the closed form; a saturated limit stays saturated; the command writes what it says.
#include <filesystem>

#include "framework/linearize.hpp"
#include "tests/cli_support.hpp"
#include "tests/test_support.hpp"

namespace blocksim::testing {
namespace {

void expect_matrix_near(const Eigen::MatrixXd& got, const Eigen::MatrixXd& want, double rel, const char* what) {
  ASSERT_EQ(got.rows(), want.rows()) << what;
  ASSERT_EQ(got.cols(), want.cols()) << what;
  const double scale = std::max(1.0, want.cwiseAbs().maxCoeff());
  EXPECT_LE((got - want).cwiseAbs().maxCoeff(), rel * scale) << what << " =\n" << got << "\nexpected\n" << want;
}

TEST(Linearize, AStateSpaceBlockGivesBackItsOwnMatrices) {
  const Eigen::MatrixXd A = (Eigen::MatrixXd(3, 3) << -1, 2, 0, -3, -4, 1, 0.5, 0, -7).finished();
  const Eigen::MatrixXd B = (Eigen::MatrixXd(3, 2) << 1, 0, 0, 2, -1, 3).finished();
  const Eigen::MatrixXd C = (Eigen::MatrixXd(2, 3) << 1, 0, 1, 0, -2, 0).finished();
  const Eigen::MatrixXd D = (Eigen::MatrixXd(2, 2) << 0.5, 0, 0, -1).finished();
  auto rows = [](const Eigen::MatrixXd& M) {
    nlohmann::json r = nlohmann::json::array();
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      nlohmann::json row = nlohmann::json::array();
      for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
      r.push_back(row);
    }
    return r;
  };
  const nlohmann::json d = {
      {"name", "ss"},
      {"blocks",
       {{{"name", "u"}, {"type", "constant"}, {"params", {{"value", {0.3, -0.2}}}}},
        {{"name", "sys"}, {"type", "state_space"},
         {"params", {{"A", rows(A)}, {"B", rows(B)}, {"C", rows(C)}, {"D", rows(D)}, {"x0", {1, -1, 2}}}}}}},
      {"connections", {{{"from", "u.y"}, {"to", "sys.u"}}}},
      {"simulation", {{"t_final", 1.0}}}};
  LoadedDiagram l = load_text(d.dump());
  const auto in = resolve_scalar_signals(*l.diagram, {"u.y"}, "--inputs");
  const auto out = resolve_scalar_signals(*l.diagram, {"sys.y"}, "--outputs");
  for (double t : {0.0, 0.7}) {
    const LinearModel m = linearize_at(*l.diagram, l.spec.simulation, t, in, out);
    expect_matrix_near(m.A, A, 1e-9, "A");
    expect_matrix_near(m.B, B, 1e-9, "B");
    expect_matrix_near(m.C, C, 1e-9, "C");
    expect_matrix_near(m.D, D, 1e-9, "D");
  }
  const LinearModel m = linearize_at(*l.diagram, l.spec.simulation, 0.0, in, out);
  EXPECT_EQ(m.states, (std::vector<std::string>{"sys.x[0]", "sys.x[1]", "sys.x[2]"}));
  EXPECT_EQ(m.inputs, (std::vector<std::string>{"u.y[0]", "u.y[1]"}));
  // Its poles are A's eigenvalues, all of them the state-space block's.
  ASSERT_FALSE(m.modes.empty());
  for (const auto& mode : m.modes) EXPECT_EQ(mode.blocks.front().first, "sys");
}

// The PD loop of diagrams/mass_spring_damper_pd.json: x'' = -4 x - 0.4 x' + u with
// u = 40 (r - x) - 8 x' while the +-20 limit is not reached.
TEST(Linearize, APdLoopIsTheClosedFormAndASaturatedLimitCutsTheLoop) {
  LoadedDiagram l = load_diagram(source_path("diagrams/mass_spring_damper_pd.json"), registry());
  const auto in = resolve_scalar_signals(*l.diagram, {"reference.y"}, "--inputs");
  const auto out = resolve_scalar_signals(*l.diagram, {"limit.y", "plant.y[0]"}, "--outputs");
  const LinearModel m = linearize_at(*l.diagram, l.spec.simulation, 0.5, in, out);
  expect_matrix_near(m.A, (Eigen::MatrixXd(2, 2) << 0, 1, -44, -8.4).finished(), 1e-8, "A");
  expect_matrix_near(m.B, (Eigen::MatrixXd(2, 1) << 0, 40).finished(), 1e-8, "B");
  expect_matrix_near(m.C, (Eigen::MatrixXd(2, 2) << -40, -8, 1, 0).finished(), 1e-8, "C");
  expect_matrix_near(m.D, (Eigen::MatrixXd(2, 1) << 40, 0).finished(), 1e-8, "D");
  // Just after the unit step the torque is at its +20 limit: held there, the loop is open.
  const LinearModel sat = linearize_at(*l.diagram, l.spec.simulation, 1.02, in, out);
  expect_matrix_near(sat.A, (Eigen::MatrixXd(2, 2) << 0, 1, -4, -0.4).finished(), 1e-7, "A saturated");
  expect_matrix_near(sat.B, Eigen::MatrixXd::Zero(2, 1), 1e-7, "B saturated");
}

TEST(Linearize, TheCommandWritesTheModelAndNamesBadSignals) {
  const auto dir = temp_dir("linearize");
  const std::string file = source_path("diagrams/fig5_nmpc_estimator49.json");
  auto r = cli({"linearize", file, "--at", "2", "--inputs", "disturbance.y", "--outputs", "tracking_error.y", "--out",
                dir.string()});
  ASSERT_EQ(r.rc, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr("controller/observer"));
  const auto j = nlohmann::json::parse(slurp(dir / "linearization.json"));
  const std::size_t n = j["states"].size();
  EXPECT_EQ(n, 4u + 4u + 2u) << "arm 4, observer 4, estimator 2";
  EXPECT_EQ(j["A"].size(), n);
  EXPECT_EQ(j["B"].size(), n);
  EXPECT_EQ(j["B"][0].size(), 2u);
  EXPECT_EQ(j["C"].size(), 2u);
  EXPECT_EQ(j["D"][0].size(), 2u);
  EXPECT_EQ(j["inputs"][1], "disturbance.y[1]");
  EXPECT_EQ(j["states"][0], "plant.x[0]");
  // The disturbance torque drives the arm's accelerations (B non-zero there) and reaches
  // the tracking error only through the arm's dynamics: D = 0.
  double largest_b = 0;
  for (const auto& row : j["B"])
    for (const auto& v : row) largest_b = std::max(largest_b, std::abs(v.get<double>()));
  EXPECT_GT(largest_b, 1e-3);
  for (const auto& row : j["D"])
    for (const auto& v : row) EXPECT_EQ(v.get<double>(), 0.0);
  r = cli({"linearize", file, "--inputs", "disturbance.yy"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("--inputs: \"disturbance.yy\": block \"disturbance\" has no output port \"yy\""));
  r = cli({"linearize", file, "--outputs", "plant.y[7]"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("plant.y has 2 element(s)"));
  r = cli({"linearize", file, "--at", "99"});
  EXPECT_EQ(r.rc, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("--at: 99 is outside [t_start, t_final]"));
}

}  // namespace
}  // namespace blocksim::testing
