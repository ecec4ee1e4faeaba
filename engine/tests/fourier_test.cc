#include "modeshaper/spec/fourier.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

namespace modeshaper::spec {
namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

// Independent reference: composite midpoint rule on the waveform's point values.
cd NumericalCoefficient(const Trajectory& tr, double period, int n, int steps = 400000) {
  cd sum = 0;
  const double h = period / steps;
  for (int i = 0; i < steps; ++i) {
    const double t = (i + 0.5) * h;
    sum += Evaluate(tr, t, period) * std::exp(cd(0, -2 * kPi * n * t / period));
  }
  return sum * h / period;
}

TEST(Fourier, CoefficientsOfEveryWaveformMatchNumericalIntegration) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const WaveformType types[] = {WaveformType::kSquare, WaveformType::kPulse, WaveformType::kSine,
                                WaveformType::kTriangle};
  for (int trial = 0; trial < 24; ++trial) {
    Trajectory tr;
    Waveform w;
    w.type = types[trial % 4];
    w.amplitude = 0.2 + 2.0 * u(rng);
    w.duty = 0.05 + 0.9 * u(rng);
    w.phase = 2 * kPi * u(rng);
    w.offset = u(rng) - 0.5;
    tr.waveform = w;
    const double period = 0.5 + 10.0 * u(rng);
    const Eigen::VectorXcd c = FourierCoefficients(tr, period, 6);
    for (int n = 1; n <= 6; ++n) {
      const cd ref = NumericalCoefficient(tr, period, n);
      // The midpoint rule on a discontinuous square wave converges as O(h): 1e-5 is ample.
      EXPECT_NEAR(std::abs(c(n - 1) - ref), 0.0, 2e-5 * w.amplitude) << "type " << trial % 4 << " n " << n;
    }
  }
}

TEST(Fourier, EvenSamplesOfATrigonometricPolynomialRecoverItsCoefficientsExactly) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  for (int k : {7, 16, 33, 100}) {
    const int h = (k - 1) / 2;
    Eigen::VectorXcd truth(h);
    for (int n = 0; n < h; ++n) truth(n) = cd(g(rng), g(rng));
    const double period = 2.5;
    Trajectory tr;
    for (int i = 0; i < k; ++i) {
      const double t = period * i / k;
      double v = 3.0;  // DC, removed
      for (int n = 1; n <= h; ++n) v += 2.0 * (truth(n - 1) * std::exp(cd(0, 2 * kPi * n * t / period))).real();
      tr.samples.push_back(v);
    }
    EXPECT_LT((FourierCoefficients(tr, period, h) - truth).norm(), 1e-12 * truth.norm()) << k << " samples";
    EXPECT_EQ(MaxHarmonics(tr), h);
  }
}

TEST(Fourier, UnevenSamplesIntegrateTheirPiecewiseLinearInterpolantExactly) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Trajectory tr;
  const double period = 4.0;
  double t = 0.1;
  while (t < 0.1 + period - 0.05) {
    tr.times.push_back(t);
    tr.samples.push_back(std::sin(t) + u(rng));
    t += 0.02 + 0.2 * u(rng);
  }
  const Eigen::VectorXcd c = FourierCoefficients(tr, period, 5);
  for (int n = 1; n <= 5; ++n) EXPECT_NEAR(std::abs(c(n - 1) - NumericalCoefficient(tr, period, n, 200000)), 0.0, 1e-6);
}

TEST(Fourier, RepresentationReproducesTheSeriesItWasBuiltFrom) {
  Eigen::MatrixXcd x(2, 2);
  x << cd(0.5, 0), cd(0, 0.25), cd(0, -0.5), cd(0.1, 0.1);
  Eigen::VectorXd times(3);
  times << 0.0, 0.3, 1.7;
  const double period = 2.0;
  Eigen::MatrixXd z = FourierRepresentation(x, period, times);
  for (int k = 0; k < 3; ++k) {
    for (int i = 0; i < 2; ++i) {
      double ref = 0;
      for (int n = 0; n < 2; ++n) ref += 2 * (x(i, n) * std::exp(cd(0, 2 * kPi * (n + 1) * times(k) / period))).real();
      EXPECT_NEAR(z(i, k), ref, 1e-14);
    }
  }
}

TEST(Fourier, HarmonicEigenvaluesFollowEquation54) {
  const auto l = HarmonicEigenvalues(3 * kPi, 0.01, 3);
  const double w = 2.0 / 3.0;
  for (int n = 1; n <= 3; ++n) {
    EXPECT_DOUBLE_EQ(l(n - 1).real(), -0.01 * n * w);
    EXPECT_DOUBLE_EQ(l(n - 1).imag(), n * w);
  }
}

}  // namespace
}  // namespace modeshaper::spec
