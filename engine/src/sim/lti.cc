#include "modeshaper/sim/lti.h"

#include <cmath>
#include <complex>
#include <limits>

#include <unsupported/Eigen/MatrixFunctions>

#include "modeshaper/error.h"
#include "modeshaper/job.h"

namespace modeshaper::sim {
namespace {
using cd = std::complex<double>;
constexpr cd kJ{0.0, 1.0};
}  // namespace

Eigen::VectorXd EvaluateInput(const SinusoidalInput& u, Eigen::Index inputs, double t) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(inputs);
  for (const auto& s : u) out += (s.phasor * std::exp(kJ * (s.omega * t))).real();
  return out;
}

Eigen::MatrixXcd SteadyStatePhasors(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b,
                                    const SinusoidalInput& u) {
  const Eigen::Index n = a.rows();
  Eigen::MatrixXcd out(n, static_cast<Eigen::Index>(u.size()));
  for (std::size_t k = 0; k < u.size(); ++k) {
    Eigen::MatrixXcd m = kJ * u[k].omega * Eigen::MatrixXcd::Identity(n, n) - a.cast<cd>();
    Eigen::PartialPivLU<Eigen::MatrixXcd> lu(m);
    const double rcond = lu.rcond();
    if (!(rcond > 1e3 * std::numeric_limits<double>::epsilon())) {
      throw JobError(ErrorCode::kResonantInput, "",
                     "input frequency " + std::to_string(u[k].omega) +
                         " rad/s coincides with an eigenvalue of A (rcond " + std::to_string(rcond) + ")");
    }
    out.col(static_cast<Eigen::Index>(k)) = lu.solve(b.cast<cd>() * u[k].phasor);
  }
  return out;
}

Eigen::VectorXd EvaluatePhasors(const Eigen::MatrixXcd& phasors, const SinusoidalInput& u, double t) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(phasors.rows());
  for (std::size_t k = 0; k < u.size(); ++k)
    out += (phasors.col(static_cast<Eigen::Index>(k)) * std::exp(kJ * (u[k].omega * t))).real();
  return out;
}

LtiResponse SimulateLti(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const SinusoidalInput& u,
                        const Eigen::VectorXd& z0, double duration, double rate,
                        const JobContext* ctx) {
  const Eigen::Index n = a.rows();
  const Eigen::Index m = b.cols();
  const Eigen::Index samples = static_cast<Eigen::Index>(std::floor(duration * rate + 1e-9)) + 1;
  const double dt = 1.0 / rate;
  Eigen::MatrixXcd phasors = SteadyStatePhasors(a, b, u);
  const Eigen::MatrixXd step = (a * dt).exp();

  LtiResponse r;
  r.times.resize(samples);
  r.states.resize(n, samples);
  r.inputs.resize(m, samples);
  r.steady.resize(n, samples);
  r.transient.resize(samples);
  Eigen::VectorXd w = z0 - EvaluatePhasors(phasors, u, 0.0);
  for (Eigen::Index k = 0; k < samples; ++k) {
    if (ctx != nullptr && (k & 1023) == 0) ctx->CheckStop();
    const double t = double(k) * dt;
    r.times(k) = t;
    r.steady.col(k) = EvaluatePhasors(phasors, u, t);
    r.states.col(k) = r.steady.col(k) + w;
    r.inputs.col(k) = EvaluateInput(u, m, t);
    r.transient(k) = w.lpNorm<Eigen::Infinity>();
    w = step * w;
  }
  r.steady_amplitude = r.steady.cwiseAbs().maxCoeff();
  r.spectral_abscissa = a.eigenvalues().real().maxCoeff();
  return r;
}

double Correlation(const Eigen::VectorXd& s, const Eigen::VectorXd& m) {
  const double den = std::sqrt(s.squaredNorm() * m.squaredNorm());
  return den > 0 ? s.dot(m) / den : 0.0;
}

Settling AmplitudeSettling(const LtiResponse& r, double tolerance) {
  Settling out;
  out.tolerance = tolerance;
  const double limit = tolerance * r.steady_amplitude;
  Eigen::Index last = -1;
  for (Eigen::Index k = r.transient.size() - 1; k >= 0; --k) {
    if (r.transient(k) > limit) {
      last = k;
      break;
    }
  }
  if (last < r.transient.size() - 1) {
    out.reached = true;
    out.time = last < 0 ? 0.0 : r.times(last + 1);
    out.predicted_time = out.time;
    return out;
  }
  const double decay = -r.spectral_abscissa;
  const double end = r.times(r.times.size() - 1);
  out.predicted_time = decay > 0 && limit > 0
                           ? end + std::log(r.transient(r.transient.size() - 1) / limit) / decay
                           : std::numeric_limits<double>::infinity();
  return out;
}

double ShapeSettlingTime(const LtiResponse& r, double period, double threshold) {
  if (r.times.size() < 2) return -1;
  const double dt = r.times(1) - r.times(0);
  const Eigen::Index per = static_cast<Eigen::Index>(std::llround(period / dt));
  if (per < 2) return -1;
  for (Eigen::Index start = 0; start + per <= r.times.size(); start += per) {
    bool ok = true;
    for (Eigen::Index i = 0; i < r.states.rows() && ok; ++i) {
      Eigen::VectorXd s = r.states.row(i).segment(start, per).transpose();
      Eigen::VectorXd m = r.steady.row(i).segment(start, per).transpose();
      ok = Correlation(s, m) >= threshold;
    }
    if (ok) return r.times(start);
  }
  return -1;
}

}  // namespace modeshaper::sim
