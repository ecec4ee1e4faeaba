#include "modeshaper/spec/specify.h"

#include <cmath>
#include <numbers>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "modeshaper/job.h"
#include "test_util.h"

namespace modeshaper::spec {
namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

// The thesis' cavity example: six 30 %-duty square waves, period 3 pi, lag P/8 per cavity.
SpecifyProblem Cavity() {
  SpecifyProblem p;
  p.period = 3 * kPi;
  p.harmonics = 3;
  p.zeta = 0.001;
  for (int k = 0; k < 6; ++k) {
    Trajectory tr;
    tr.waveform = Waveform{WaveformType::kSquare, 1.0, 0.3, 2 * kPi * k / 8, 0.0};
    p.trajectories.push_back(tr);
  }
  return p;
}

Eigen::MatrixXcd Tilde(const Eigen::MatrixXcd& x) {
  Eigen::MatrixXcd xt(x.rows(), 2 * x.cols());
  xt << x, x.conjugate();
  return xt;
}

Eigen::VectorXcd Tilde(const Eigen::VectorXcd& l) {
  Eigen::VectorXcd lt(2 * l.size());
  lt << l, l.conjugate();
  return lt;
}

TEST(Specify, CavityExampleIsRealWithTheSpecifiedEigenvalues) {
  const SpecifyResult r = Specify(Cavity());
  ASSERT_TRUE(r.complete);
  EXPECT_LT(r.imag_residual, 1e-12);
  EXPECT_LT(r.eigen_error, 1e-9);
  // Independent check of eq. 42 through eq. 28: A~ X~ = X~ Lambda~.
  const Eigen::MatrixXcd xt = Tilde(r.x);
  EXPECT_LT((r.a.cast<cd>() * xt - xt * Tilde(r.lambda).asDiagonal().toDenseMatrix()).norm(), 1e-12);
}

TEST(Specify, RandomSampledTrajectorySetsSatisfyAXEqualsXLambda) {
  std::mt19937 rng(2024);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 20; ++trial) {
    SpecifyProblem p;
    p.period = 1.0 + trial;
    p.zeta = 0.002 + 0.01 * trial;
    const int n = 2 * (1 + trial % 5);
    for (int i = 0; i < n; ++i) {
      Trajectory tr;
      const int k = n + 1 + trial;  // any count, not a power of two
      for (int s = 0; s < k; ++s) tr.samples.push_back(g(rng));
      p.trajectories.push_back(tr);
    }
    const SpecifyResult r = Specify(p);
    const Eigen::MatrixXcd xt = Tilde(r.x);
    const Eigen::MatrixXcd residual = r.a.cast<cd>() * xt - xt * Tilde(r.lambda).asDiagonal().toDenseMatrix();
    EXPECT_LT(residual.norm(), 1e-9 * (1 + r.a.norm()) * xt.norm()) << "trial " << trial;
    EXPECT_LT(r.eigen_error, 1e-8) << "trial " << trial;
  }
}

TEST(Specify, ExactForcingFromTheSteadyStateReproducesTheFourierRepresentation) {
  const SpecifyProblem p = Cavity();
  const SpecifyResult r = Specify(p);
  const auto u = ForcingInput(*r.exact, r.omega);
  const Eigen::VectorXd z0 = sim::EvaluatePhasors(sim::SteadyStatePhasors(r.a, r.input_matrix, u), u, 0.0);
  const sim::LtiResponse resp = sim::SimulateLti(r.a, r.input_matrix, u, z0, 2 * p.period, 25.0);
  const Eigen::MatrixXd fourier = FourierRepresentation(r.x, p.period, resp.times);
  EXPECT_LT((resp.states - fourier).cwiseAbs().maxCoeff(), 1e-9);
}

// An independent integrator (classical RK4 at a small step) against the closed form.
TEST(Specify, ClosedFormResponseMatchesAnIndependentIntegratorFromRest) {
  const SpecifyProblem p = Cavity();
  const SpecifyResult r = Specify(p);
  const auto u = ForcingInput(*r.approx, r.omega);
  const Eigen::VectorXd z0 = Eigen::VectorXd::Zero(r.states);
  const double duration = 30.0;
  const sim::LtiResponse resp = sim::SimulateLti(r.a, r.input_matrix, u, z0, duration, 10.0);
  auto f = [&](double t, const Eigen::VectorXd& z) {
    return Eigen::VectorXd(r.a * z + r.input_matrix * sim::EvaluateInput(u, r.input_matrix.cols(), t));
  };
  Eigen::VectorXd z = z0;
  const double h = 1e-3;
  double t = 0;
  Eigen::Index next = 1;
  double worst = 0;
  while (next < resp.times.size()) {
    const Eigen::VectorXd k1 = f(t, z), k2 = f(t + h / 2, z + h / 2 * k1), k3 = f(t + h / 2, z + h / 2 * k2),
                          k4 = f(t + h, z + h * k3);
    z += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    t += h;
    if (std::abs(t - resp.times(next)) < h / 2) {
      worst = std::max(worst, (z - resp.states.col(next)).cwiseAbs().maxCoeff());
      ++next;
    }
  }
  EXPECT_LT(worst, 1e-9 * std::max(1.0, resp.states.cwiseAbs().maxCoeff()));
}

TEST(Specify, LongRunFromRestSettlesOntoThePredictedPeriodicResponse) {
  const SpecifyProblem p = Cavity();
  const SpecifyResult r = Specify(p);
  const auto u = ForcingInput(*r.exact, r.omega);
  const sim::LtiResponse resp =
      sim::SimulateLti(r.a, r.input_matrix, u, Eigen::VectorXd::Zero(6), 7000.0, 5.0);
  const sim::Settling st = sim::AmplitudeSettling(resp, 0.02);
  EXPECT_TRUE(st.reached);
  // The slowest mode decays at zeta * w = 6.7e-4 /s: 2 % takes ln(50)/6.7e-4 ~ 5.9e3 s at most.
  EXPECT_GT(st.time, 1000.0);
  EXPECT_LT(st.time, 6000.0);
  const Eigen::Index k = resp.times.size();
  const Eigen::MatrixXd last = resp.states.rightCols(50);
  const Eigen::MatrixXd fourier = FourierRepresentation(r.x, p.period, resp.times.tail(50));
  EXPECT_LT((last - fourier).cwiseAbs().maxCoeff(), 0.02 * fourier.cwiseAbs().maxCoeff());
  (void)k;
}

// Seeded random sampled sets, from rest: once the transient has decayed the simulated response
// (closed-form steady state (jwI - A~)^-1 B U + matrix-exponential transient, which knows nothing
// of X) must be the periodic response specify predicts: the Fourier representation 2 Re(X e^{jnwt})
// for full actuation, and for fewer inputs than states a response whose per-state correlation
// with the Fourier representation is the fidelity specify reports for its least-squares forcing.
TEST(Specify, RandomSetsFromRestSettleOntoThePredictedPeriodicResponse) {
  std::mt19937 rng(77);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    SpecifyProblem p;
    p.period = 1.0 + 4.0 * u(rng);
    p.zeta = 0.05 + 0.15 * u(rng);
    const int n = 2 * (1 + trial % 4);
    for (int i = 0; i < n; ++i) {
      Trajectory tr;
      const int k = n + 2 + trial % 3;
      for (int s = 0; s < k; ++s) tr.samples.push_back(g(rng));
      p.trajectories.push_back(tr);
    }
    const bool full = trial % 2 == 0;
    if (!full) {
      p.input_matrix = Eigen::MatrixXd::NullaryExpr(n, n / 2, [&] { return g(rng); });
    }
    const SpecifyResult r = Specify(p);
    ASSERT_TRUE(r.complete);
    EXPECT_EQ(r.modal_forcing, full) << "trial " << trial;
    const auto forcing = ForcingInput(*r.exact, r.omega);
    // e^{A~ t} is bounded by cond(X~) e^{-zeta w t}: wait until that is below 1e-11.
    const double decay = p.zeta * r.omega;
    const int per = 64;
    const double duration = std::ceil((std::log(r.condition) + 25.0) / decay / p.period) * p.period;
    const sim::LtiResponse resp = sim::SimulateLti(r.a, r.input_matrix, forcing, Eigen::VectorXd::Zero(n),
                                                   duration, per / p.period);
    const Eigen::MatrixXd last = resp.states.rightCols(per);
    const Eigen::MatrixXd fourier = FourierRepresentation(r.x, p.period, resp.times.tail(per));
    const double scale = fourier.cwiseAbs().maxCoeff();
    if (full) {
      EXPECT_LT((last - fourier).cwiseAbs().maxCoeff(), 1e-7 * scale) << "trial " << trial;
      EXPECT_LT(r.exact->residual.maxCoeff(), 1e-9) << "trial " << trial;
    } else {
      for (int i = 0; i < n; ++i) {
        const double rho = sim::Correlation(last.row(i).transpose(), fourier.row(i).transpose());
        EXPECT_NEAR(rho, r.exact->fidelity(i), 1e-6) << "trial " << trial << " state " << i;
      }
    }
  }
}

TEST(Specify, SingleInputForcingOfTheCavityIsFeasibleByLeastSquares) {
  SpecifyProblem p = Cavity();
  p.input_matrix = Eigen::MatrixXd::Zero(6, 1);
  p.input_matrix(0, 0) = 1.0;
  const SpecifyResult r = Specify(p);
  for (Eigen::Index n = 0; n < 3; ++n) EXPECT_LT(r.exact->residual(n), 0.01);
  EXPECT_GT(r.exact->fidelity.minCoeff(), 0.999);
}

TEST(Specify, MechanicalCompletionDerivesVelocitiesAsLambdaTimesPositions) {
  SpecifyProblem p;
  p.period = 2.0;
  p.zeta = 0.01;
  p.completion = Completion::kMechanical;
  for (int k = 0; k < 3; ++k) {
    Trajectory tr;
    tr.waveform = Waveform{WaveformType::kPulse, 1.0, 0.4, 0.7 * k, 0.0};
    p.trajectories.push_back(tr);
  }
  const SpecifyResult r = Specify(p);
  ASSERT_EQ(r.states, 6);
  for (int n = 0; n < 3; ++n)
    for (int i = 0; i < 3; ++i) EXPECT_LT(std::abs(r.x(i, n) - r.lambda(n) * r.x(3 + i, n)), 1e-14);
  // Kinematic rows of A~ come out as identities: d x_i / dt = x_i_dot.
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 6; ++j) EXPECT_NEAR(r.a(3 + i, j), i == j ? 1.0 : 0.0, 1e-12);
}

TEST(Specify, GeneralCompletionWithAnIntegratorChainMatchesMechanical) {
  SpecifyProblem mech;
  mech.period = 2.0;
  mech.zeta = 0.01;
  mech.completion = Completion::kMechanical;
  mech.velocity_first = false;
  for (int k = 0; k < 2; ++k) {
    Trajectory tr;
    tr.waveform = Waveform{WaveformType::kTriangle, 1.0, 0.3, 1.1 * k, 0.0};
    mech.trajectories.push_back(tr);
  }
  // Specify the velocities' kinematic counterparts: x_kd = (lambda I - A22)^-1 A21 x_s with
  // A21 = I, A22 = 0 gives x_kd = x_s / lambda, i.e. x_s plays the velocity.
  SpecifyProblem gen = mech;
  gen.completion = Completion::kGeneral;
  gen.a21 = Eigen::MatrixXd::Identity(2, 2);
  gen.a22 = Eigen::MatrixXd::Zero(2, 2);
  const SpecifyResult rg = Specify(gen);
  for (int n = 0; n < 2; ++n)
    for (int i = 0; i < 2; ++i) EXPECT_LT(std::abs(rg.x(2 + i, n) * rg.lambda(n) - rg.x(i, n)), 1e-14);
}

TEST(Specify, FewerHarmonicsLeaveTheRemainingEigenstatesUnspecified) {
  SpecifyProblem p = Cavity();
  p.harmonics = 2;
  const SpecifyResult r = Specify(p);
  EXPECT_FALSE(r.complete);
  EXPECT_EQ(r.x.cols(), 2);
  EXPECT_EQ(r.a.size(), 0);
}

TEST(Specify, IdenticalTrajectoriesAreNamedAsDependent) {
  SpecifyProblem p = Cavity();
  p.trajectories[4] = p.trajectories[1];
  try {
    Specify(p);
    FAIL() << "expected singular_eigenvectors";
  } catch (const JobError& e) {
    EXPECT_EQ(e.error().code, ErrorCode::kSingularEigenvectors);
    EXPECT_NE(e.error().message.find("dependent trajectories: /spec/trajectories/1 /spec/trajectories/4"), std::string::npos) << e.error().message;
    EXPECT_NE(e.error().message.find("(cond = "), std::string::npos) << e.error().message;
    EXPECT_EQ(e.error().path, "/spec/trajectories");
  }
}

TEST(Specify, EvenlySpacedSixCavityWaveMakesTheThirdHarmonicAStandingWave) {
  SpecifyProblem p = Cavity();
  for (int k = 0; k < 6; ++k) p.trajectories[k].waveform->phase = 2 * kPi * k / 6;
  try {
    Specify(p);
    FAIL() << "expected singular_eigenvectors";
  } catch (const JobError& e) {
    EXPECT_EQ(e.error().code, ErrorCode::kSingularEigenvectors);
    EXPECT_NE(e.error().message.find("harmonics involved: 3"), std::string::npos) << e.error().message;
  }
}

TEST(Specify, OddStateCountIsATypedError) {
  SpecifyProblem p = Cavity();
  p.harmonics = 0;
  p.trajectories.pop_back();
  try {
    Specify(p);
    FAIL();
  } catch (const JobError& e) {
    EXPECT_EQ(e.error().code, ErrorCode::kOddStateCount);
    EXPECT_EQ(e.error().path, "/spec/trajectories");
  }
}

// --- the same through the job interface ------------------------------------------------------

Json CavityJob() {
  Json trs = Json::array();
  for (int k = 0; k < 6; ++k)
    trs.push_back({{"name", "V" + std::to_string(k + 1)}, {"waveform", "square"}, {"duty", 0.3}, {"phase", 2 * kPi * k / 8}});
  return {{"kind", "specify"}, {"spec", {{"period", 3 * kPi}, {"damping_ratio", 0.001}, {"trajectories", trs}}}};
}

TEST(SpecifyJob, ReportsTheCheckedFiguresOfTheCavityExample) {
  const Json out = testing::Run(CavityJob());
  ASSERT_EQ(out["status"], "ok") << out.dump(2);
  const Json& r = out["result"];
  EXPECT_EQ(r["states"], 6);
  EXPECT_EQ(r["harmonics"], 3);
  EXPECT_LT(r["checks"]["eigenvalue_relative_error"].get<double>(), 1e-9);
  EXPECT_EQ(r["forcing"]["exact"]["sinusoids"].size(), 3u);
  EXPECT_EQ(r["a_tilde"]["rows"], 6);
  // Solver statistics (deterministic: the same job gives the same result; the time is the
  // envelope's wall_time_s).
  EXPECT_EQ(r["statistics"]["closed_form_trajectories"], 6);
  EXPECT_EQ(r["statistics"]["sampled_trajectories"], 0);
  EXPECT_EQ(r["statistics"]["input_rank"], 6);
  EXPECT_NE(r["statistics"]["forcing_solver"].get<std::string>().find("modal"), std::string::npos);
  Json single = CavityJob();
  single["spec"]["inputs"] = {{"columns", {1}}};
  const Json one = testing::Run(single);
  ASSERT_EQ(one["status"], "ok") << one.dump(2);
  EXPECT_EQ(one["result"]["statistics"]["input_rank"], 1);
  EXPECT_NE(one["result"]["statistics"]["forcing_solver"].get<std::string>().find("least squares"), std::string::npos);
  EXPECT_GE(out["wall_time_s"].get<double>(), 0.0);
}

// Counting states and harmonics needs no numerics: `validate` must reject what `run` would.
TEST(SpecifyJob, ValidateRejectsStateAndHarmonicCountsRunWouldReject) {
  using testing::ExpectError;
  Json j = CavityJob();
  EXPECT_EQ(ValidateJob(j)["status"], "valid");

  j["spec"]["harmonics"] = 4;
  ExpectError(ValidateJob(j), "too_many_harmonics", "/spec/harmonics");

  j = CavityJob();
  j["spec"]["trajectories"].erase(5);
  ExpectError(ValidateJob(j), "odd_state_count", "/spec/trajectories");
  j["spec"]["harmonics"] = 2;  // a partial specification of N = 5 is fine
  EXPECT_EQ(ValidateJob(j)["status"], "valid") << ValidateJob(j).dump();

  j = CavityJob();
  j["spec"]["trajectories"][0] = {{"samples", {1.0, 2.0, 0.0, 1.0, 0.5}}};
  ExpectError(ValidateJob(j), "too_many_harmonics", "/spec/trajectories/0/samples");

  j = CavityJob();
  j["spec"]["damping_ratio"] = std::numeric_limits<double>::quiet_NaN();
  ExpectError(ValidateJob(j), "non_finite", "/spec/damping_ratio");
}

TEST(SpecifyJob, SimulationReportsItsStatistics) {
  Json j = CavityJob();
  j["spec"]["simulate"] = {{"duration", 100.0}, {"sample_rate", 5.0}};
  const Json out = testing::Run(j);
  ASSERT_EQ(out["status"], "ok") << out.dump(2);
  const Json& r = out["result"];
  EXPECT_EQ(r["simulation"]["statistics"]["samples_computed"], 501);
  EXPECT_EQ(r["simulation"]["statistics"]["matrix_exponentials"], 1);
}

TEST(SpecifyJob, BadInputsNameTheirField) {
  using testing::ExpectError;
  Json j = CavityJob();
  j["spec"]["harmonics"] = 4;
  ExpectError(testing::Run(j), "too_many_harmonics", "/spec/harmonics");

  j = CavityJob();
  j["spec"]["trajectories"][2]["duty"] = 1.5;
  ExpectError(testing::Run(j), "invalid_spec", "/spec/trajectories/2/duty");

  j = CavityJob();
  j["spec"]["trajectories"][0] = {{"samples", {1.0, 2.0, std::numeric_limits<double>::infinity(), 0.0}}};
  ExpectError(testing::Run(j), "non_finite", "/spec/trajectories/0/samples/2");

  j = CavityJob();
  j["spec"]["trajectories"][0] = {{"samples", {1.0, 2.0, 0.0, 1.0, 0.5}}};
  ExpectError(testing::Run(j), "too_many_harmonics", "/spec/trajectories/0/samples");

  j = CavityJob();
  j["spec"]["trajectories"][1] = {{"samples", {0.0, 1.0, 2.0}}, {"times", {0.0, 1.0, 3 * kPi}}};
  ExpectError(testing::Run(j), "invalid_spec", "/spec/trajectories/1/samples");

  j = CavityJob();
  j["spec"]["trajectories"][1] = {{"samples", {0.0, 1.0, 2.0}}, {"times", {0.0, 2.0, 1.0}}};
  ExpectError(testing::Run(j), "invalid_spec", "/spec/trajectories/1/times/2");

  j = CavityJob();
  j["spec"]["trajectories"] = Json::array();
  ExpectError(testing::Run(j), "invalid_spec", "/spec/trajectories");

  j = CavityJob();
  j["spec"]["trajectories"][3]["waveform"] = "sawtooth";
  ExpectError(testing::Run(j), "invalid_spec", "/spec/trajectories/3/waveform");

  j = CavityJob();
  j["spec"]["periodd"] = 1;
  ExpectError(testing::Run(j), "invalid_spec", "/spec/periodd");

  j = CavityJob();
  j["spec"]["inputs"] = {{"columns", {0}}};
  ExpectError(testing::Run(j), "invalid_spec", "/spec/inputs/columns/0");

  j = CavityJob();
  j["spec"]["damping_ratio"] = 0;
  ExpectError(testing::Run(j), "invalid_spec", "/spec/damping_ratio");

  j = CavityJob();
  j["spec"]["period"] = "long";
  ExpectError(testing::Run(j), "invalid_spec", "/spec/period");

  // X~ Lambda~ X~^-1 is real up to rounding (4e-16 here): a tolerance below that is violated.
  j = CavityJob();
  j["spec"]["real_tolerance"] = 1e-300;
  ExpectError(testing::Run(j), "not_real", "/spec/real_tolerance");

  j = CavityJob();
  j["spec"]["trajectories"][4] = j["spec"]["trajectories"][1];
  ExpectError(testing::Run(j), "singular_eigenvectors", "/spec/trajectories");

  j = CavityJob();
  j["spec"]["trajectories"][0] = {{"samples", Json::array()}};
  ExpectError(testing::Run(j), "invalid_spec", "/spec/trajectories/0/samples");

  j = CavityJob();
  j["spec"]["trajectories"][1] = {{"samples", {0.0, 1.0, 2.0}}, {"times", {0.0, 1.0, 4 * kPi}}};
  ExpectError(testing::Run(j), "invalid_spec", "/spec/trajectories/1/times");
}

}  // namespace
}  // namespace modeshaper::spec
