// Control blocks: transfer functions (continuous and discrete), PID (continuous and
// discrete), quantizer and band-limited noise, each against a closed form or a statistic
// it must have.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <string>

#include "blocks/discrete/band_limited_noise.hpp"
#include "blocks/standard_blocks.hpp"
#include "tests/test_support.hpp"
#include "framework/loader/diagram_loader.hpp"
#include "framework/solve/simulator.hpp"

namespace blocksim {
namespace {

using nlohmann::json;

using testing::registry;  // every built-in block (tests/test_support.hpp)

SimulationResult run(const json& d) {
  LoadedDiagram ld = load_diagram_text(d.dump(), registry());
  SimulationResult r = simulate(*ld.diagram, ld.spec.simulation);
  EXPECT_TRUE(r.complete) << r.failure;
  return r;
}

// Column `name` at the row at (or last before) t.
double at(const SimulationResult& r, const std::string& name, double t) {
  const int c = r.column(name);
  EXPECT_GE(c, 0) << name;
  double v = NAN;
  for (std::size_t i = 0; i < r.rows(); ++i)
    if (r.times[i] <= t + 1e-12) v = r.at(i, static_cast<std::size_t>(c));
  return v;
}

// A source feeding `block.in`, the block's output logged.
json one_block(const json& source, const json& block, const std::string& in, const std::string& out, double t_final,
               double interval) {
  return {{"name", "one"},
          {"blocks", {source, block}},
          {"connections",
           {{{"from", source["name"].get<std::string>() + ".y"}, {"to", block["name"].get<std::string>() + "." + in}}}},
          {"log", {block["name"].get<std::string>() + "." + out}},
          {"simulation", {{"t_final", t_final}, {"output_interval", interval}, {"rtol", 1e-10}, {"atol", 1e-12}}}};
}
const json kOne = {{"name", "src"}, {"type", "constant"}, {"params", {{"value", 1.0}}}};

TEST(TransferFunction, StepResponsesAreTheClosedForms) {
  // (s + 2) / (s + 1): 2 - e^-t (direct feedthrough at t = 0: y(0) = 1).
  const auto a = run(
      one_block(kOne, {{"name", "g"}, {"type", "transfer_function"}, {"params", {{"num", {1, 2}}, {"den", {1, 1}}}}},
                "u", "y", 3, 0.1));
  for (double t : {0.0, 0.5, 1.0, 3.0}) EXPECT_NEAR(at(a, "g.y[0]", t), 2 - std::exp(-t), 1e-8) << t;
  // 1 / (s^2 + 2 zeta w s + w^2), underdamped: (1 - e^(-zeta w t) (cos wd t + zeta w / wd sin wd t)) / w^2.
  const double w = 3.0, z = 0.2, wd = w * std::sqrt(1 - z * z);
  const auto b = run(one_block(kOne,
                               {{"name", "g"},
                                {"type", "transfer_function"},
                                {"params", {{"num", {2.0}}, {"den", {2.0, 4 * z * w, 2 * w * w}}}}},
                               "u", "y", 4, 0.1));
  for (double t : {0.3, 1.0, 2.5, 4.0})
    EXPECT_NEAR(at(b, "g.y[0]", t),
                (1 - std::exp(-z * w * t) * (std::cos(wd * t) + z * w / wd * std::sin(wd * t))) / (w * w), 1e-8)
        << t;
}

TEST(TransferFunction, ImproperOrConstantRatiosAreRejectedAtTheirParameter) {
  for (const auto& [params, path, message] : std::vector<std::tuple<json, std::string, std::string>>{
           {{{"num", {1, 2, 3}}, {"den", {1, 1}}}, "/blocks/1/params/num", "must be proper"},
           {{{"num", {1}}, {"den", {0, 1}}}, "/blocks/1/params/den", "a0 must not be 0"},
           {{{"num", {1}}, {"den", {2}}}, "/blocks/1/params/den", "degree 1 or more"}}) {
    try {
      load_diagram_text(
          one_block(kOne, {{"name", "g"}, {"type", "transfer_function"}, {"params", params}}, "u", "y", 1, 0.1).dump(),
          registry());
      ADD_FAILURE() << params.dump();
    } catch (const InputError& e) {
      ASSERT_FALSE(e.diagnostics().empty());
      EXPECT_EQ(e.diagnostics().items()[0].path, path) << e.what();
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
}

TEST(DiscreteTransferFunction, OutputsFollowTheDifferenceEquation) {
  // A ramp u(t) = t sampled every T = 0.1. (0.5 z + 0.2) / (z^2 - 0.3 z + 0.1):
  // y_k = 0.3 y_(k-1) - 0.1 y_(k-2) + 0.5 u_(k-1) + 0.2 u_(k-2); (z + 0.5) / (z - 0.5):
  // y_k = 0.5 y_(k-1) + u_k + 0.5 u_(k-1) (the input at the same hit).
  const double T = 0.1;
  const json d = {
      {"name", "dtf"},
      {"blocks",
       {{{"name", "clock"}, {"type", "integrator"}},
        kOne,
        {{"name", "g"},
         {"type", "discrete_transfer_function"},
         {"params", {{"num", {0.5, 0.2}}, {"den", {1, -0.3, 0.1}}, {"sample_time", T}}}},
        {{"name", "h"},
         {"type", "discrete_transfer_function"},
         {"params", {{"num", {2, 1}}, {"den", {2, -1}}, {"sample_time", T}}}}}},
      {"connections", {{{"from", "src.y"}, {"to", "clock.u"}}, {{"from", "clock.y"}, {"to", {"g.u", "h.u"}}}}},
      {"log", {"g.y", "h.y"}},
      {"simulation", {{"t_final", 2.0}, {"output_interval", T / 2}, {"rtol", 1e-12}, {"atol", 1e-14}}}};
  const auto r = run(d);
  double g1 = 0, g2 = 0, h1 = 0;
  for (int k = 0; k < 20; ++k) {
    const double u1 = (k - 1) * T, u2 = (k - 2) * T;
    const double g = k >= 1 ? 0.3 * g1 - 0.1 * g2 + 0.5 * u1 + (k >= 2 ? 0.2 * u2 : 0.0) : 0.0;
    const double h = 0.5 * h1 + k * T + (k >= 1 ? 0.5 * u1 : 0.0);
    EXPECT_NEAR(at(r, "g.y[0]", k * T + T / 2), g, 1e-9) << "k = " << k;
    EXPECT_NEAR(at(r, "h.y[0]", k * T + T / 2), h, 1e-9) << "k = " << k;
    g2 = g1, g1 = g, h1 = h;
  }
}

TEST(Pid, ProportionalIntegralAndFilteredDerivativeAreTheClosedForms) {
  // e = 2: u = Kp e + Ki e t.
  const auto pi =
      run(one_block({{"name", "src"}, {"type", "constant"}, {"params", {{"value", 2.0}}}},
                    {{"name", "c"}, {"type", "pid"}, {"params", {{"Kp", 3}, {"Ki", 4}}}}, "e", "u", 1, 0.1));
  for (double t : {0.0, 0.5, 1.0}) EXPECT_NEAR(at(pi, "c.u[0]", t), 6 + 8 * t, 1e-8) << t;
  // e = t: Kd N s / (s + N) applied to a ramp is Kd (1 - e^(-N t)).
  json d = one_block(kOne, {{"name", "c"}, {"type", "pid"}, {"params", {{"Kp", 0}, {"Kd", 0.5}, {"N", 10}}}}, "e", "u",
                     1, 0.1);
  d["blocks"].push_back({{"name", "clock"}, {"type", "integrator"}});
  d["connections"] = {{{"from", "src.y"}, {"to", "clock.u"}}, {{"from", "clock.y"}, {"to", "c.e"}}};
  const auto pd = run(d);
  for (double t : {0.1, 0.3, 1.0}) EXPECT_NEAR(at(pd, "c.u[0]", t), 0.5 * (1 - std::exp(-10 * t)), 1e-8) << t;
}

TEST(Pid, TheIntegralStopsAtTheLimitAndTheOutputLeavesItAtOnce) {
  // e = +1 until t = 1, then -1; Ki = 1, upper = 0.5: u = t up to 0.5, held there, and
  // from t = 1 on 0.5 - (t - 1) (a wound-up integral, at 1, would keep u at 0.5 until 1.5).
  const json d = one_block({{"name", "src"},
                            {"type", "piecewise_constant"},
                            {"params", {{"times", {1.0}}, {"values", {{-1.0}}}, {"initial", 1.0}}}},
                           {{"name", "c"}, {"type", "pid"}, {"params", {{"Kp", 0}, {"Ki", 1}, {"upper", 0.5}}}}, "e",
                           "u", 2, 0.05);
  const auto r = run(d);
  for (const auto& [t, u] : std::vector<std::pair<double, double>>{
           {0.25, 0.25}, {0.75, 0.5}, {1.0, 0.5}, {1.2, 0.3}, {1.45, 0.05}, {2.0, -0.5}})
    EXPECT_NEAR(at(r, "c.u[0]", t), u, 1e-7) << "t = " << t;
  EXPECT_EQ(r.state_events, 1);  // into the limit at 0.5 (it leaves at the step at t = 1, a time event)
}

TEST(DiscretePid, IntegralDerivativeAndAntiWindupFollowTheirRecurrences) {
  const double T = 0.1, N = 5, Kd = 0.4;
  // e = 1: forward Euler, u_k = Ki k T.
  const auto i = run(
      one_block(kOne, {{"name", "c"}, {"type", "discrete_pid"}, {"params", {{"Kp", 0}, {"Ki", 2}, {"sample_time", T}}}},
                "e", "u", 1, T / 2));
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(at(i, "c.u[0]", k * T + T / 2), 2 * k * T, 1e-12) << k;
  // e_k = k T: the backward-Euler filter gives D_k = Kd (1 - (1 + N T)^-k).
  json d = one_block(
      kOne,
      {{"name", "c"}, {"type", "discrete_pid"}, {"params", {{"Kp", 0}, {"Kd", Kd}, {"N", N}, {"sample_time", T}}}}, "e",
      "u", 2, T / 2);
  d["blocks"].push_back({{"name", "clock"}, {"type", "integrator"}});
  d["connections"] = {{{"from", "src.y"}, {"to", "clock.u"}}, {{"from", "clock.y"}, {"to", "c.e"}}};
  const auto pd = run(d);
  for (int k = 0; k < 20; ++k)
    EXPECT_NEAR(at(pd, "c.u[0]", k * T + T / 2), Kd * (1 - std::pow(1 + N * T, -k)), 1e-9) << k;
  // Anti-windup: e = +1 then -1 from t = 1, upper = 0.25: I stops at 0.3 (u = 0.25), and
  // at the first hit with e < 0 it falls: u_11 = 0.2 (wound up, I_10 = 1 would hold 0.25).
  const auto aw = run(one_block({{"name", "src"},
                                 {"type", "piecewise_constant"},
                                 {"params", {{"times", {0.95}}, {"values", {{-1.0}}}, {"initial", 1.0}}}},
                                {{"name", "c"},
                                 {"type", "discrete_pid"},
                                 {"params", {{"Kp", 0}, {"Ki", 1}, {"upper", 0.25}, {"sample_time", T}}}},
                                "e", "u", 1.5, T / 2));
  const double expect[] = {0, 0.1, 0.2, 0.25, 0.25, 0.25, 0.25, 0.25, 0.25, 0.25, 0.25, 0.2, 0.1, 0.0};
  for (int k = 0; k < 14; ++k) EXPECT_NEAR(at(aw, "c.u[0]", k * T + T / 2), expect[k], 1e-12) << "k = " << k;
}

TEST(Quantizer, RoundsToTheIntervalAndLocatesEveryLevelChange) {
  // sin t over one period with q = 0.25 crosses the level boundaries (2j + 1) q / 2
  // 4 times rising to 1, 8 falling to -1, 4 rising back: 16 events.
  const double q = 0.25;
  const auto r = run(one_block({{"name", "src"}, {"type", "sine"}, {"params", {{"omega", 1.0}}}},
                               {{"name", "qz"}, {"type", "quantizer"}, {"params", {{"interval", q}}}}, "u", "y",
                               2 * M_PI - 0.01, 0.01));
  EXPECT_EQ(r.state_events, 16);
  const int c = r.column("qz.y[0]");
  int checked = 0;
  for (std::size_t i = 0; i < r.rows(); ++i) {
    const double s = std::sin(r.times[i]);
    if (std::abs(std::abs(std::fmod(s / q, 1.0)) - 0.5) < 1e-6) continue;  // at a boundary: either side
    EXPECT_EQ(r.at(i, static_cast<std::size_t>(c)), q * std::round(s / q)) << "t = " << r.times[i];
    ++checked;
  }
  EXPECT_GT(checked, 600);
}

TEST(BandLimitedNoise, HasItsPowerOverTsIsWhiteAndRepeatsWithItsSeed) {
  // 10 000 samples of variance P / Ts = 2: the sample mean within 4 sigma of 0, the
  // variance within 6 %, the lag-1 correlation within 4 / sqrt(n) of 0.
  const double P = 0.02, T = 0.01;
  auto noise = [&](long seed) {
    return run(
        {{"name", "noise"},
         {"blocks",
          {{{"name", "n"},
            {"type", "band_limited_noise"},
            {"params", {{"power", P}, {"seed", seed}, {"sample_time", T}, {"size", 2}}}}}},
         {"log", {"n.y"}},
         {"simulation", {{"t_final", 100 - T / 2}, {"output_interval", T / 2}, {"solver", "rk4"}, {"dt", T / 2}}}});
  };
  const auto a = noise(7), b = noise(7), c = noise(8);
  EXPECT_EQ(a.values, b.values);
  EXPECT_NE(a.values, c.values);
  for (std::size_t col = 0; col < 2; ++col) {
    std::vector<double> x;
    for (std::size_t i = 0; i + 1 < a.rows(); i += 2) {
      EXPECT_EQ(a.at(i, col), a.at(i + 1, col)) << "held between hits, t = " << a.times[i];
      x.push_back(a.at(i, col));
    }
    const double n = static_cast<double>(x.size());
    ASSERT_EQ(x.size(), 10000u);
    double mean = 0, var = 0, r1 = 0;
    for (double v : x) mean += v / n;
    for (double v : x) var += (v - mean) * (v - mean) / (n - 1);
    for (std::size_t k = 1; k < x.size(); ++k) r1 += (x[k] - mean) * (x[k - 1] - mean) / ((n - 1) * var);
    EXPECT_LT(std::abs(mean), 4 * std::sqrt(P / T / n)) << col;
    EXPECT_NEAR(var, P / T, 0.06 * P / T) << col;
    EXPECT_LT(std::abs(r1), 4 / std::sqrt(n)) << col;
  }
  // The two elements are different streams.
  EXPECT_NE(a.at(0, 0), a.at(0, 1));
  EXPECT_NE(blocks::BandLimitedNoise::standard_normal(7, 0, 1), blocks::BandLimitedNoise::standard_normal(7, 0, 2));
}

}  // namespace
}  // namespace blocksim
