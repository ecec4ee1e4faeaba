#pragma once
// Fourier-Eigenstate Specification (thesis ch. IV, eq. 30-55): designer trajectories ->
// Fourier coefficients -> eigenvectors X = F/2 and lightly damped eigenvalues at the harmonics
// -> desired A~ = X Lambda X^-1.
//
// Convention (the thesis' eq. 35-37 mix a sine phase with an exponential series; we take the
// physically consistent reading): a trajectory's periodic part is
//   f(t) - mean = sum_n 2 Re(c_n e^{j n w t}),   c_n = (1/P) int_0^P f(t) e^{-j n w t} dt,
// so F_n = 2 c_n = a_n - j b_n and X_n = F_n / 2 = c_n (eq. 46), and z(t) = 2 Re(X w(t)).
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace modeshaper::spec {

enum class WaveformType { kSquare, kPulse, kSine, kTriangle };

// A parametric trajectory over one period P, delayed by `phase` radians of the fundamental
// (a lag of phase/(2 pi) * P seconds):
//   square   : amplitude on a fraction `duty` of the period, 0 elsewhere
//   pulse    : raised-cosine bump of width duty*P and height amplitude
//   sine     : amplitude * sin(w t)
//   triangle : rises 0 -> amplitude over duty*P, falls back over the rest (duty 0.5: symmetric)
// `offset` is added everywhere (and removed again with the DC term).
struct Waveform {
  WaveformType type = WaveformType::kSquare;
  double amplitude = 1.0;
  double duty = 0.5;
  double phase = 0.0;
  double offset = 0.0;
};

// One state's desired trajectory: a waveform, or samples over one period. Samples are evenly
// spaced at t_k = k P / K unless `times` are given (strictly increasing, spanning less than
// one period, or exactly one period when the last sample repeats the first).
struct Trajectory {
  std::string name;
  std::optional<Waveform> waveform;
  std::vector<double> samples;
  std::vector<double> times;
};

double Evaluate(const Waveform& w, double t, double period);
double Evaluate(const Trajectory& tr, double t, double period);

// c_1..c_H of eq. 34-39 (DC removed). Exact for waveforms; the DFT for evenly spaced samples;
// the exact integral of the periodic piecewise-linear interpolant for uneven samples.
Eigen::VectorXcd FourierCoefficients(const Trajectory& tr, double period, int harmonics);

// The mean over one period (the DC term eq. 36 drops), offset included.
double Mean(const Trajectory& tr, double period);

// The desired trajectory at the points where it is known: its samples (one period, a
// repeated end point dropped), or `count` even points of a waveform.
void DesiredSamples(const Trajectory& tr, double period, int count, Eigen::VectorXd* times,
                    Eigen::VectorXd* values);

// The largest harmonic count a trajectory supports without aliasing (samples) or unbounded.
int MaxHarmonics(const Trajectory& tr);

// eq. 54: lambda_n = -zeta n w + j n w, n = 1..H.
Eigen::VectorXcd HarmonicEigenvalues(double period, double zeta, int harmonics);

// eq. 40: the Fourier representation 2 Re(sum_n X_n e^{j n w t}) at time t (one column per t).
Eigen::MatrixXd FourierRepresentation(const Eigen::MatrixXcd& x, double period,
                                      const Eigen::VectorXd& times);

}  // namespace modeshaper::spec
