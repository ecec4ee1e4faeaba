#pragma once
// Exact response of dz/dt = A z + B u to a sum of sinusoids (figs. 20-21, 26-27): the periodic
// steady state in closed form through (jw I - A)^-1 B, plus the transient e^{A t}(z0 - z_ss(0))
// propagated by the matrix exponential of one sample step. No fixed-step integrator is
// involved: the samples are exact up to rounding.
#include <vector>

#include <Eigen/Dense>

namespace modeshaper {
class JobContext;
}

namespace modeshaper::sim {

// u(t) = sum_k Re(phasor_k e^{j omega_k t}); in sine form amplitude |phasor| and phase
// arg(phasor) + pi/2, i.e. |p| sin(w t + arg p + pi/2).
struct Sinusoid {
  double omega = 0;
  Eigen::VectorXcd phasor;
};
using SinusoidalInput = std::vector<Sinusoid>;

Eigen::VectorXd EvaluateInput(const SinusoidalInput& u, Eigen::Index inputs, double t);

// Steady-state state phasors, one column per sinusoid: (j w I - A)^-1 B phasor.
// Throws JobError(kResonantInput) when j w is (numerically) an eigenvalue of A.
Eigen::MatrixXcd SteadyStatePhasors(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                    const SinusoidalInput& u);
Eigen::VectorXd EvaluatePhasors(const Eigen::MatrixXcd& phasors, const SinusoidalInput& u, double t);

struct LtiResponse {
  Eigen::VectorXd times;
  Eigen::MatrixXd states;      // N x K
  Eigen::MatrixXd inputs;      // m x K
  Eigen::MatrixXd steady;      // N x K periodic steady state
  Eigen::VectorXd transient;   // infinity norm of z - z_ss per sample
  double steady_amplitude = 0; // max |z_ss| over the samples
  double spectral_abscissa = 0;// max Re lambda(A)
};

// Samples at t_k = k / rate, k = 0..floor(duration * rate). ctx (optional) is polled for cancel.
LtiResponse SimulateLti(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const SinusoidalInput& u,
                        const Eigen::VectorXd& z0, double duration, double rate,
                        const JobContext* ctx = nullptr);

// eq. 16: rho = int s m / sqrt(int s^2 int m^2), on uniformly sampled signals.
double Correlation(const Eigen::VectorXd& s, const Eigen::VectorXd& m);

struct Settling {
  bool reached = false;
  double time = 0;            // last time the transient exceeded tol * steady amplitude
  double predicted_time = 0;  // from the slowest mode when not reached within the run
  double tolerance = 0;
};
Settling AmplitudeSettling(const LtiResponse& r, double tolerance);

// First period start t (multiple of the period) from which the simulated window [t, t+P)
// correlates with the steady state at >= threshold for every state. -1 when never.
double ShapeSettlingTime(const LtiResponse& r, double period, double threshold);

}  // namespace modeshaper::sim
