#include "modeshaper/sim/lti.h"

#include <cmath>
#include <complex>
#include <algorithm>
#include <limits>
#include <stdexcept>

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
                                    const SinusoidalInput& u, const std::string& forcing_path) {
  const Eigen::Index n = a.rows();
  Eigen::MatrixXcd out(n, static_cast<Eigen::Index>(u.size()));
  for (std::size_t k = 0; k < u.size(); ++k) {
    Eigen::MatrixXcd m = kJ * u[k].omega * Eigen::MatrixXcd::Identity(n, n) - a.cast<cd>();
    Eigen::PartialPivLU<Eigen::MatrixXcd> lu(m);
    const double rcond = lu.rcond();
    if (!(rcond > 1e3 * std::numeric_limits<double>::epsilon())) {
      const std::string path = forcing_path.empty() ? "" : forcing_path + "/" + std::to_string(k) + "/omega";
      throw JobError(ErrorCode::kResonantInput, path,
                     (path.empty() ? "" : path + " = ") + "input frequency " + std::to_string(u[k].omega) +
                         " rad/s coincides with an eigenvalue of A (rcond " + std::to_string(std::isnan(rcond) ? 0.0 : rcond) + ")");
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
                        const JobContext* ctx, const Sampling& sampling) {
  const Eigen::Index n = a.rows();
  const Eigen::Index m = b.cols();
  const Eigen::Index samples = static_cast<Eigen::Index>(std::floor(duration * rate + 1e-9)) + 1;
  const double dt = 1.0 / rate;
  const Eigen::MatrixXcd phasors = SteadyStatePhasors(a, b, u);
  const Eigen::MatrixXd step = (a * dt).exp();
  const Eigen::Index stride = std::max<Eigen::Index>(1, sampling.stride);
  const Eigen::Index tail_start = samples - std::clamp<Eigen::Index>(sampling.tail, 0, samples);
  auto keep = [&](Eigen::Index k) { return k % stride == 0 || k >= tail_start; };
  Eigen::Index stored = 0;
  for (Eigen::Index k = 0; k < tail_start; k += stride) ++stored;
  stored += samples - tail_start;

  LtiResponse r;
  r.dt = dt;
  r.samples = samples;
  r.kept.reserve(static_cast<std::size_t>(stored));
  r.times.resize(stored);
  r.states.resize(n, stored);
  r.inputs.resize(m, stored);
  r.steady.resize(n, stored);
  r.transient.resize(samples);

  // Shape settling on the fly: per-state sums of s m, s^2, m^2 over the current period window.
  const Eigen::Index per = sampling.period > 0 ? static_cast<Eigen::Index>(std::llround(sampling.period / dt)) : 0;
  const bool shape = per >= 2;
  Eigen::ArrayXd sm, ss, mm;
  if (shape) {
    sm = ss = mm = Eigen::ArrayXd::Zero(n);
    r.shape_computed = true;
  } else if (sampling.period > 0) {
    r.shape_computed = true;  // a period shorter than two samples: never settles (as ShapeSettlingTime)
  }

  Eigen::VectorXd w = z0 - EvaluatePhasors(phasors, u, 0.0);
  Eigen::VectorXd steady(n), z(n), next(n);
  double amplitude = 0;
  Eigen::Index col = 0;
  for (Eigen::Index k = 0; k < samples; ++k) {
    if (ctx != nullptr && (k & 1023) == 0) ctx->CheckStop();
    const double t = double(k) * dt;
    steady = EvaluatePhasors(phasors, u, t);
    z = steady + w;
    amplitude = std::max(amplitude, steady.cwiseAbs().maxCoeff());
    r.transient(k) = w.lpNorm<Eigen::Infinity>();
    if (keep(k)) {
      r.kept.push_back(k);
      r.times(col) = t;
      r.steady.col(col) = steady;
      r.states.col(col) = z;
      r.inputs.col(col) = EvaluateInput(u, m, t);
      ++col;
    }
    if (shape && r.shape_time < 0) {
      sm += z.array() * steady.array();
      ss += z.array().square();
      mm += steady.array().square();
      if (k % per == per - 1) {  // window [k - per + 1, k] complete
        bool ok = true;
        for (Eigen::Index i = 0; i < n && ok; ++i) {
          const double den = std::sqrt(ss(i) * mm(i));
          ok = (den > 0 ? sm(i) / den : 0.0) >= sampling.shape_threshold;
        }
        if (ok) r.shape_time = double(k - per + 1) * dt;
        sm.setZero();
        ss.setZero();
        mm.setZero();
      }
    }
    next.noalias() = step * w;
    w.swap(next);
  }
  r.steady_amplitude = amplitude;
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
    out.time = last < 0 ? 0.0 : double(last + 1) * r.dt;
    out.predicted_time = out.time;
    return out;
  }
  const double decay = -r.spectral_abscissa;
  const double end = double(r.samples - 1) * r.dt;
  out.predicted_time = decay > 0 && limit > 0
                           ? end + std::log(r.transient(r.transient.size() - 1) / limit) / decay
                           : std::numeric_limits<double>::infinity();
  return out;
}

double ShapeSettlingTime(const LtiResponse& r, double period, double threshold) {
  if (!r.KeptAll()) throw std::logic_error("ShapeSettlingTime needs every sample kept");
  if (r.times.size() < 2) return -1;
  const double dt = r.dt;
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
