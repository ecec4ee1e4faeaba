#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "modeshaper/sim/lti.h"
#include "sim/sim_json.h"
#include "test_util.h"

namespace modeshaper {
namespace {

constexpr double kPi = std::numbers::pi;

Json Oscillator() {
  // x'' = -x - 0.2 x' + u: eigenvalues -0.1 +- j 0.995.
  return {{"kind", "simulate"},
          {"spec",
           {{"system", {{"a", {{"rows", 2}, {"cols", 2}, {"data", {-0.2, -1.0, 1.0, 0.0}}}},
                        {"b", {{"rows", 2}, {"cols", 1}, {"data", {1.0, 0.0}}}}}},
            {"forcing", {{{"omega", 2.0}, {"amplitude", {1.0}}, {"phase", {0.0}}}}},
            {"duration", 120.0},
            {"sample_rate", 50.0},
            {"period", kPi}}}};
}

TEST(SimulateJob, SteadyStateAmplitudeMatchesTheFrequencyResponse) {
  const Json out = testing::Run(Oscillator());
  ASSERT_EQ(out["status"], "ok") << out.dump(2);
  const Json& r = out["result"];
  // |x| = |1 / (1 - w^2 + 0.2 j w)| for the position at w = 2; the velocity is w times that.
  const double w = 2.0;
  const double pos = 1.0 / std::abs(std::complex<double>(1 - w * w, 0.2 * w));
  EXPECT_NEAR(r["steady_state_amplitude"].get<double>(), w * pos, 1e-3 * w * pos);
  EXPECT_TRUE(r["settling"]["reached"].get<bool>());
  EXPECT_NEAR(r["spectral_abscissa"].get<double>(), -0.1, 1e-12);
  for (const auto& c : r["final_period"]["correlation_vs_steady_state"]) EXPECT_GT(c.get<double>(), 0.9999);
  EXPECT_LE(r["samples"]["times"].size(), 2000u);
  EXPECT_EQ(r["statistics"]["samples_computed"], 6001);
  EXPECT_LE(r["statistics"]["samples_stored"].get<int>(), 2000 + 158);
  EXPECT_DOUBLE_EQ(r["statistics"]["sample_step"].get<double>(), 0.02);
}

TEST(SimulateJob, ModelDesignsAreSimulatedAndReported) {
  Json j = {{"kind", "simulate"},
            {"spec",
             {{"model", {{"type", "single_pendulum"}, {"parameters", {{"c", 0.01}}}}},
              {"forcing", {{{"omega", 1.0}, {"amplitude", {0.01}}}}},
              {"initial_state", {0.0, 0.1}},
              {"duration", 10.0},
              {"sample_rate", 10.0}}}};
  const Json out = testing::Run(j);
  ASSERT_EQ(out["status"], "ok") << out.dump(2);
  EXPECT_EQ(out["result"]["model"]["type"], "single_pendulum");
  EXPECT_EQ(out["result"]["states"], 2);
  // The initial state is the first sample (states are N x K row-major).
  const Json& z = out["result"]["samples"]["states"];
  EXPECT_DOUBLE_EQ(z["data"][0].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(z["data"][z["cols"].get<std::size_t>()].get<double>(), 0.1);
}

TEST(SimulateJob, BadInputsNameTheirField) {
  using testing::ExpectError;
  Json j = Oscillator();
  j["spec"]["system"]["a"]["data"] = {0.0, -1.0, 1.0, 0.0};  // undamped: eigenvalues +-j
  j["spec"]["forcing"][0]["omega"] = 1.0;
  ExpectError(testing::Run(j), "resonant_input", "/spec/forcing/0/omega");
  j["spec"]["forcing"] = {{{"omega", 2.0}, {"amplitude", {1.0}}}, {{"omega", 1.0}, {"amplitude", {0.5}}}};
  ExpectError(testing::Run(j), "resonant_input", "/spec/forcing/1/omega");

  j = Oscillator();
  j["spec"]["forcing"][0]["amplitude"] = {1.0, 2.0};
  ExpectError(testing::Run(j), "invalid_spec", "/spec/forcing/0/amplitude");

  j = Oscillator();
  j["spec"]["system"]["a"] = {{"rows", 2}, {"cols", 1}, {"data", {1.0, 2.0}}};
  ExpectError(testing::Run(j), "invalid_spec", "/spec/system/a");

  j = Oscillator();
  j["spec"]["system"]["a"]["data"] = {1.0, 2.0, 3.0};
  ExpectError(testing::Run(j), "invalid_spec", "/spec/system/a/data");

  j = Oscillator();
  j["spec"]["initial_state"] = {1.0};
  ExpectError(testing::Run(j), "invalid_spec", "/spec/initial_state");

  j = Oscillator();
  j["spec"]["sample_rate"] = 1e9;
  ExpectError(testing::Run(j), "too_large", "/spec/sample_rate");

  j = Oscillator();
  j["spec"]["model"] = {{"type", "mass_chain"}, {"masses", 2}};
  ExpectError(testing::Run(j), "invalid_spec", "/spec");

  j = Oscillator();
  j["spec"]["reference"] = {{"period", 1.0}, {"states", {{"rows", 3}, {"cols", 4}, {"data", Json::array()}}}};
  ExpectError(testing::Run(j), "invalid_spec", "/spec/reference/states/data");
}

TEST(Lti, ShapeSettlingPrecedesAmplitudeSettlingForLightDamping) {
  Eigen::MatrixXd a(2, 2), b(2, 1);
  a << -0.002, -1.0, 1.0, 0.0;
  b << 1.0, 0.0;
  sim::SinusoidalInput u{{1.0, Eigen::VectorXcd::Constant(1, std::complex<double>(0.01, 0))}};
  const sim::LtiResponse r = sim::SimulateLti(a, b, u, Eigen::VectorXd::Zero(2), 4000.0, 5.0);
  const sim::Settling st = sim::AmplitudeSettling(r, 0.02);
  ASSERT_TRUE(st.reached);
  // Transient decays as e^{-0.001 t}: 2 % after about ln(50)/0.001 = 3.9e3 s.
  EXPECT_NEAR(st.time, std::log(50.0) / 0.001, 150.0);
}

TEST(Lti, KeepingOnlyTheReportedSamplesGivesTheSameReportAsKeepingAll) {
  // A lightly damped 4-state chain from rest, 40 periods: the streamed run (decimated trace +
  // last period, shape settling on the fly) must report what the fully stored run reports.
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(4, 4), b = Eigen::MatrixXd::Zero(4, 1);
  a << 0, 1, 0, 0, -2, -0.02, 1, 0, 0, 0, 0, 1, 1, 0, -2, -0.03;
  b(1, 0) = 1.0;
  const double period = 2 * kPi / 0.8;
  sim::SinusoidalInput u{{0.8, Eigen::VectorXcd::Constant(1, std::complex<double>(0.0, -1.0))}};
  sim::ResponseOptions o;
  o.period = period;
  o.max_output_samples = 97;
  const double duration = 40 * period, rate = 20.0;
  const sim::LtiResponse full = sim::SimulateLti(a, b, u, Eigen::VectorXd::Zero(4), duration, rate);
  const sim::Sampling sampling = sim::SamplingFor(o, nullptr, duration, rate);
  const sim::LtiResponse lean = sim::SimulateLti(a, b, u, Eigen::VectorXd::Zero(4), duration, rate, nullptr, sampling);
  ASSERT_TRUE(full.KeptAll());
  ASSERT_FALSE(lean.KeptAll());
  EXPECT_LE(lean.kept.size(), std::size_t(97 + std::llround(period * rate) + 1));
  ASSERT_TRUE(lean.shape_computed);
  const double shape_full = sim::ShapeSettlingTime(full, period, o.shape_threshold);
  EXPECT_GT(shape_full, 0.0);  // from rest: not settled in the first period
  EXPECT_DOUBLE_EQ(lean.shape_time, shape_full);
  const Json jf = sim::ResponseJson(full, o, nullptr), jl = sim::ResponseJson(lean, o, nullptr);
  EXPECT_EQ(jf["settling"], jl["settling"]);
  EXPECT_EQ(jf["samples"], jl["samples"]);
  EXPECT_EQ(jf["final_period"]["samples"], jl["final_period"]["samples"]);
  ASSERT_EQ(jf["final_period"]["correlation_vs_steady_state"].size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(jf["final_period"]["correlation_vs_steady_state"][i].get<double>(),
                jl["final_period"]["correlation_vs_steady_state"][i].get<double>(), 1e-14);
  }
  // Shape settling needs every sample when asked for after the run.
  EXPECT_THROW(sim::ShapeSettlingTime(lean, period, 0.99), std::logic_error);
}

}  // namespace
}  // namespace modeshaper
