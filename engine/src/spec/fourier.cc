#include "modeshaper/spec/fourier.h"

#include <cmath>
#include <complex>
#include <numbers>

namespace modeshaper::spec {
namespace {

using cd = std::complex<double>;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr cd kJ{0.0, 1.0};

// Wraps t into [0, period).
double Wrap(double t, double period) {
  double s = std::fmod(t, period);
  return s < 0 ? s + period : s;
}

// int_a^b e^{-j k s} ds
cd ExpIntegral(double k, double a, double b) {
  if (k == 0.0) return {b - a, 0.0};
  return (std::exp(-kJ * k * a) - std::exp(-kJ * k * b)) / (kJ * k);
}

// int_a^b s e^{-j k s} ds, antiderivative e^{-jks}(j s / k + 1 / k^2).
cd RampIntegral(double k, double a, double b) {
  if (k == 0.0) return {(b * b - a * a) / 2.0, 0.0};
  auto g = [k](double s) { return std::exp(-kJ * k * s) * (kJ * s / k + 1.0 / (k * k)); };
  return g(b) - g(a);
}

// (1/P) int over one period of the undelayed waveform times e^{-j n w s}.
cd UndelayedCoefficient(const Waveform& w, double period, int n) {
  const double k = n * kTwoPi / period;
  const double a = w.amplitude;
  const double width = w.duty * period;
  switch (w.type) {
    case WaveformType::kSquare:
      return a * ExpIntegral(k, 0.0, width) / period;
    case WaveformType::kPulse: {
      // (1 - cos(W s)) / 2 on [0, width], W = 2 pi / width.
      const double big_w = kTwoPi / width;
      cd flat = ExpIntegral(k, 0.0, width);
      cd wave = 0.5 * (ExpIntegral(k - big_w, 0.0, width) + ExpIntegral(k + big_w, 0.0, width));
      return a * 0.5 * (flat - wave) / period;
    }
    case WaveformType::kSine:
      return n == 1 ? cd(0.0, -a / 2.0) : cd(0.0, 0.0);
    case WaveformType::kTriangle: {
      cd sum = 0.0;
      if (width > 0) sum += (a / width) * RampIntegral(k, 0.0, width);
      if (width < period) {
        const double fall = period - width;
        sum += (a / fall) * (period * ExpIntegral(k, width, period) - RampIntegral(k, width, period));
      }
      return sum / period;
    }
  }
  return 0.0;
}

double UndelayedValue(const Waveform& w, double s, double period) {
  const double width = w.duty * period;
  switch (w.type) {
    case WaveformType::kSquare:
      return s < width ? w.amplitude : 0.0;
    case WaveformType::kPulse:
      return s < width ? w.amplitude * 0.5 * (1.0 - std::cos(kTwoPi * s / width)) : 0.0;
    case WaveformType::kSine:
      return w.amplitude * std::sin(kTwoPi * s / period);
    case WaveformType::kTriangle:
      if (s < width) return w.amplitude * s / width;
      return w.amplitude * (period - s) / (period - width);
  }
  return 0.0;
}

bool Even(const Trajectory& tr) { return tr.times.empty(); }

// Sample times and values of one period, with a repeated end point dropped.
void PeriodSamples(const Trajectory& tr, double period, std::vector<double>* t,
                   std::vector<double>* f) {
  *f = tr.samples;
  if (Even(tr)) {
    t->resize(f->size());
    for (std::size_t i = 0; i < f->size(); ++i) (*t)[i] = period * double(i) / double(f->size());
    return;
  }
  *t = tr.times;
  if (t->size() >= 2 && std::abs((t->back() - t->front()) - period) <= 1e-12 * period) {
    t->pop_back();
    f->pop_back();
  }
}

}  // namespace

double Evaluate(const Waveform& w, double t, double period) {
  const double lag = w.phase / kTwoPi * period;
  return w.offset + UndelayedValue(w, Wrap(t - lag, period), period);
}

double Evaluate(const Trajectory& tr, double t, double period) {
  if (tr.waveform) return Evaluate(*tr.waveform, t, period);
  std::vector<double> ts, fs;
  PeriodSamples(tr, period, &ts, &fs);
  // Periodic piecewise-linear interpolation between samples.
  const double s = Wrap(t - ts.front(), period) + ts.front();
  std::size_t i = 0;
  while (i + 1 < ts.size() && ts[i + 1] <= s) ++i;
  const double t0 = ts[i];
  const double t1 = i + 1 < ts.size() ? ts[i + 1] : ts.front() + period;
  const double f1 = i + 1 < ts.size() ? fs[i + 1] : fs.front();
  return fs[i] + (f1 - fs[i]) * (s - t0) / (t1 - t0);
}

int MaxHarmonics(const Trajectory& tr) {
  if (tr.waveform) return 1 << 20;
  std::size_t k = tr.samples.size();
  if (!tr.times.empty() && tr.times.size() >= 2 && k >= 2) {
    // A repeated end point carries no information.
    k -= 1;
  }
  return k < 2 ? 0 : static_cast<int>((k - 1) / 2);
}

namespace {

// c_n for n = first..last (n = 0 is the mean of the periodic part without the offset).
Eigen::VectorXcd Coefficients(const Trajectory& tr, double period, int first, int last) {
  Eigen::VectorXcd c(last - first + 1);
  if (tr.waveform) {
    const double lag = tr.waveform->phase / kTwoPi * period;
    for (int n = first; n <= last; ++n) {
      const double k = n * kTwoPi / period;
      c(n - first) = std::exp(-kJ * k * lag) * UndelayedCoefficient(*tr.waveform, period, n);
    }
    return c;
  }
  std::vector<double> ts, fs;
  PeriodSamples(tr, period, &ts, &fs);
  const std::size_t m = fs.size();
  for (int n = first; n <= last; ++n) {
    const double k = n * kTwoPi / period;
    cd sum = 0.0;
    if (Even(tr)) {
      for (std::size_t i = 0; i < m; ++i) sum += fs[i] * std::exp(-kJ * k * ts[i]);
      c(n - first) = sum / double(m);
      continue;
    }
    // Exact integral of the periodic piecewise-linear interpolant, segment by segment.
    for (std::size_t i = 0; i < m; ++i) {
      const double t0 = ts[i];
      const double t1 = i + 1 < m ? ts[i + 1] : ts.front() + period;
      const double f0 = fs[i];
      const double f1 = i + 1 < m ? fs[i + 1] : fs.front();
      const double slope = (f1 - f0) / (t1 - t0);
      sum += (f0 - slope * t0) * ExpIntegral(k, t0, t1) + slope * RampIntegral(k, t0, t1);
    }
    c(n - first) = sum / period;
  }
  return c;
}

}  // namespace

Eigen::VectorXcd FourierCoefficients(const Trajectory& tr, double period, int harmonics) {
  return Coefficients(tr, period, 1, harmonics);
}

double Mean(const Trajectory& tr, double period) {
  const double offset = tr.waveform ? tr.waveform->offset : 0.0;
  return Coefficients(tr, period, 0, 0)(0).real() + offset;
}

void DesiredSamples(const Trajectory& tr, double period, int count, Eigen::VectorXd* times,
                    Eigen::VectorXd* values) {
  if (tr.waveform) {
    times->resize(count);
    values->resize(count);
    for (int k = 0; k < count; ++k) {
      (*times)(k) = period * k / count;
      (*values)(k) = Evaluate(*tr.waveform, (*times)(k), period);
    }
    return;
  }
  std::vector<double> ts, fs;
  PeriodSamples(tr, period, &ts, &fs);
  *times = Eigen::Map<Eigen::VectorXd>(ts.data(), static_cast<Eigen::Index>(ts.size()));
  *values = Eigen::Map<Eigen::VectorXd>(fs.data(), static_cast<Eigen::Index>(fs.size()));
}

Eigen::VectorXcd HarmonicEigenvalues(double period, double zeta, int harmonics) {
  const double w = kTwoPi / period;
  Eigen::VectorXcd lambda(harmonics);
  for (int n = 1; n <= harmonics; ++n) lambda(n - 1) = cd(-zeta * n * w, n * w);
  return lambda;
}

Eigen::MatrixXd FourierRepresentation(const Eigen::MatrixXcd& x, double period,
                                      const Eigen::VectorXd& times) {
  const double w = kTwoPi / period;
  Eigen::MatrixXd z(x.rows(), times.size());
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    Eigen::VectorXcd phasor(x.cols());
    for (Eigen::Index n = 0; n < x.cols(); ++n) phasor(n) = std::exp(kJ * (double(n + 1) * w * times(k)));
    z.col(k) = 2.0 * (x * phasor).real();
  }
  return z;
}

}  // namespace modeshaper::spec
