#pragma once
// Exact response of dz/dt = A z + B u to a sum of sinusoids (figs. 20-21, 26-27): the periodic
// steady state in closed form through (jw I - A)^-1 B, plus the transient e^{A t}(z0 - z_ss(0))
// propagated by the matrix exponential of one sample step. No fixed-step integrator is
// involved: the samples are exact up to rounding.
#include <string>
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
// Throws JobError(kResonantInput) when j w is (numerically) an eigenvalue of A, with the path
// forcing_path + "/k/omega" of the k-th sinusoid (just "" when forcing_path is empty).
Eigen::MatrixXcd SteadyStatePhasors(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                    const SinusoidalInput& u, const std::string& forcing_path = "");
Eigen::VectorXd EvaluatePhasors(const Eigen::MatrixXcd& phasors, const SinusoidalInput& u, double t);

// Which samples SimulateLti keeps. The default keeps all K of them; a caller that reports only a
// decimated trace and the last period keeps those, so memory is O(N (K / stride + tail) + K)
// instead of O(N K) (5e6 samples of 16 states would otherwise take 1.3 GB), and gets the shape
// settling time computed on the fly.
struct Sampling {
  Eigen::Index stride = 1;        // keep samples k with k % stride == 0
  Eigen::Index tail = 0;          // and the last `tail` samples
  double period = 0;              // > 0: compute shape_time on the fly for this period
  double shape_threshold = 0.99;
};

struct LtiResponse {
  double dt = 0;                  // 1 / rate
  Eigen::Index samples = 0;       // K, all computed samples t_k = k dt
  std::vector<Eigen::Index> kept; // indices k of the stored columns, increasing
  Eigen::VectorXd times;          // t_k of the stored columns
  Eigen::MatrixXd states;         // N x stored
  Eigen::MatrixXd inputs;         // m x stored
  Eigen::MatrixXd steady;         // N x stored periodic steady state
  Eigen::VectorXd transient;      // infinity norm of z - z_ss, every one of the K samples
  double steady_amplitude = 0;    // max |z_ss| over the K samples
  double spectral_abscissa = 0;   // max Re lambda(A)
  bool shape_computed = false;    // shape_time below is valid (Sampling::period > 0)
  double shape_time = -1;         // as ShapeSettlingTime, -1 when never
  bool KeptAll() const { return static_cast<Eigen::Index>(kept.size()) == samples; }
};

// Samples at t_k = k / rate, k = 0..floor(duration * rate). ctx (optional) is polled for cancel.
LtiResponse SimulateLti(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const SinusoidalInput& u,
                        const Eigen::VectorXd& z0, double duration, double rate,
                        const JobContext* ctx = nullptr, const Sampling& sampling = {});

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
// correlates with the steady state at >= threshold for every state. -1 when never. Needs every
// sample kept (the default Sampling); otherwise use the on-the-fly LtiResponse::shape_time.
double ShapeSettlingTime(const LtiResponse& r, double period, double threshold);

}  // namespace modeshaper::sim
