#include "modeshaper/spec/specify.h"

#include <cmath>
#include <complex>
#include <numbers>
#include <sstream>

#include "modeshaper/assignment.h"
#include "modeshaper/error.h"

namespace modeshaper::spec {
namespace {

using cd = std::complex<double>;
constexpr cd kJ{0.0, 1.0};
constexpr int kFidelitySamples = 512;

std::string Fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

int StateCount(const SpecifyProblem& p) {
  const int n = static_cast<int>(p.trajectories.size());
  switch (p.completion) {
    case Completion::kNone: return n;
    case Completion::kMechanical: return 2 * n;
    case Completion::kGeneral: return n + static_cast<int>(p.a22.rows());
  }
  return n;
}

// Which trajectory a state row comes from (-1 for a generally derived state).
int TrajectoryOfState(const SpecifyProblem& p, int state) {
  const int n = static_cast<int>(p.trajectories.size());
  switch (p.completion) {
    case Completion::kNone: return state;
    case Completion::kMechanical: return state % n;  // both orders stack n rows twice
    case Completion::kGeneral: return state < n ? state : -1;
  }
  return state;
}

void CheckHarmonics(const SpecifyProblem& p, int states, int harmonics) {
  if (p.harmonics == 0 && states % 2 != 0) {
    throw JobError(ErrorCode::kOddStateCount, "/spec/trajectories",
                   "N = " + std::to_string(states) +
                       " states: a full specification pairs every eigenvalue with its conjugate, so N "
                       "must be even (give fewer harmonics for a partial specification, or use the "
                       "optimize job for odd N)");
  }
  if (2 * harmonics > states) {
    throw JobError(ErrorCode::kTooManyHarmonics, "/spec/harmonics",
                   "/spec/harmonics = " + std::to_string(harmonics) + ": must be <= N/2 = " +
                       std::to_string(states / 2));
  }
  for (std::size_t i = 0; i < p.trajectories.size(); ++i) {
    const int max_h = MaxHarmonics(p.trajectories[i]);
    if (harmonics > max_h) {
      const std::string path = "/spec/trajectories/" + std::to_string(i) + "/samples";
      throw JobError(ErrorCode::kTooManyHarmonics, path,
                     path + ": " + std::to_string(p.trajectories[i].samples.size()) +
                         " samples resolve at most " + std::to_string(max_h) + " harmonics, " +
                         std::to_string(harmonics) + " asked");
    }
  }
}

// eq. 25-27 applied per harmonic.
Eigen::MatrixXcd CompleteEigenvectors(const SpecifyProblem& p, const Eigen::MatrixXcd& xs,
                                      const Eigen::VectorXcd& lambda, int states) {
  const Eigen::Index h = xs.cols();
  Eigen::MatrixXcd x(states, h);
  switch (p.completion) {
    case Completion::kNone:
      x = xs;
      break;
    case Completion::kMechanical: {
      Eigen::MatrixXcd vel = xs * lambda.asDiagonal();
      if (p.velocity_first) x << vel, xs;
      else x << xs, vel;
      break;
    }
    case Completion::kGeneral: {
      const Eigen::Index k = p.a22.rows();
      for (Eigen::Index c = 0; c < h; ++c) {
        Eigen::MatrixXcd m = lambda(c) * Eigen::MatrixXcd::Identity(k, k) - p.a22.cast<cd>();
        Eigen::PartialPivLU<Eigen::MatrixXcd> lu(m);
        if (!(lu.rcond() > 1e-13)) {
          throw JobError(ErrorCode::kSingularEigenvectors, "/spec/completion/a22",
                         "/spec/completion/a22: lambda_" + std::to_string(c + 1) +
                             " I - A22 is singular, so the derived states are undefined");
        }
        x.col(c) << xs.col(c), lu.solve(p.a21.cast<cd>() * xs.col(c));
      }
      break;
    }
  }
  return x;
}

void CheckConditioning(const SpecifyProblem& p, const Eigen::MatrixXcd& xt, double* condition) {
  // Singular values only; the vectors are computed just to explain a failure.
  const Eigen::VectorXd s = Eigen::BDCSVD<Eigen::MatrixXcd>(xt).singularValues();
  const double smin = s(s.size() - 1);
  *condition = smin > 0 ? s(0) / smin : std::numeric_limits<double>::infinity();
  if (*condition <= p.condition_limit) return;
  Eigen::BDCSVD<Eigen::MatrixXcd> svd(xt, Eigen::ComputeFullU | Eigen::ComputeFullV);
  // Name the dependent trajectories (square case: left null vector) and harmonics (right).
  std::ostringstream who;
  const int harmonics = static_cast<int>(xt.cols() / 2);
  if (xt.rows() == xt.cols()) {
    Eigen::VectorXcd u = svd.matrixU().col(xt.cols() - 1);
    const double umax = u.cwiseAbs().maxCoeff();
    who << "dependent trajectories:";
    std::vector<int> seen;
    for (Eigen::Index i = 0; i < u.size(); ++i) {
      if (std::abs(u(i)) < 0.05 * umax) continue;
      int t = TrajectoryOfState(p, static_cast<int>(i));
      if (t < 0 || std::find(seen.begin(), seen.end(), t) != seen.end()) continue;
      seen.push_back(t);
      who << " /spec/trajectories/" << t << (p.trajectories[t].name.empty() ? "" : " (" + p.trajectories[t].name + ")");
    }
  }
  Eigen::VectorXcd v = svd.matrixV().col(xt.cols() - 1);
  const double vmax = v.cwiseAbs().maxCoeff();
  who << "; harmonics involved:";
  for (int n = 0; n < harmonics; ++n) {
    if (std::abs(v(n)) >= 0.05 * vmax || std::abs(v(n + harmonics)) >= 0.05 * vmax) who << " " << n + 1;
  }
  throw JobError(ErrorCode::kSingularEigenvectors, "/spec/trajectories",
                 "the eigenvector matrix X~ = [X, conj(X)] is singular or ill-conditioned (cond = " +
                     Fmt(*condition) + " > " + Fmt(p.condition_limit) + "); " + who.str());
}

// Periodic signals from phasors (one column per harmonic), over one period at
// kFidelitySamples points: Re(P E) with E(n, k) = e^{j (n+1) theta_k}.
Eigen::MatrixXd PeriodicSignal(const Eigen::MatrixXcd& phasors_by_harmonic) {
  const Eigen::Index h = phasors_by_harmonic.cols();
  Eigen::MatrixXcd e(h, kFidelitySamples);
  for (int k = 0; k < kFidelitySamples; ++k) {
    const double theta = 2.0 * std::numbers::pi * k / kFidelitySamples;
    for (Eigen::Index n = 0; n < h; ++n) e(n, k) = std::exp(kJ * (double(n + 1) * theta));
  }
  return (phasors_by_harmonic * e).real();
}

Eigen::VectorXd RowCorrelations(const Eigen::MatrixXd& s, const Eigen::MatrixXd& m) {
  Eigen::VectorXd out(s.rows());
  for (Eigen::Index i = 0; i < s.rows(); ++i)
    out(i) = sim::Correlation(s.row(i).transpose(), m.row(i).transpose());
  return out;
}

// The modal transfer of harmonic n (eq. 107, 50): G(jnw) = (jnw I - Lambda~)^-1 B', applied
// to inputs without forming X~ G: the state phasor of U is X~ (d_n .* (B' U)).
struct ModalTransfer {
  const Eigen::MatrixXcd& xt;
  const Eigen::MatrixXcd& bprime;  // eq. 105: B' = X~^-1 B
  const Eigen::VectorXcd& lt;
  double omega;

  Eigen::VectorXcd Resolvent(int n) const {  // d_n = 1 / (j n w - lambda_k)
    const cd s = kJ * (double(n + 1) * omega);
    return (s * Eigen::VectorXcd::Ones(lt.size()) - lt).cwiseInverse();
  }
  Eigen::VectorXcd StatePhasor(int n, const Eigen::VectorXcd& u) const {
    return xt * Resolvent(n).cwiseProduct(bprime * u);
  }
};

ForcingSolution Fidelity(ForcingSolution f, const ModalTransfer& g, const Eigen::MatrixXcd& target) {
  Eigen::MatrixXcd achieved(target.rows(), target.cols());
  f.residual.resize(target.cols());
  for (Eigen::Index n = 0; n < target.cols(); ++n) {
    achieved.col(n) = g.StatePhasor(static_cast<int>(n), f.phasors.col(n));
    const double norm = target.col(n).norm();
    f.residual(n) = norm > 0 ? (achieved.col(n) - target.col(n)).norm() / norm : 0.0;
  }
  f.fidelity = RowCorrelations(PeriodicSignal(achieved), PeriodicSignal(target));
  return f;
}

// eq. 52: min || X~ G(jnw) U_n - F_n || per harmonic, F_n = 2 X_n = 2 X~ e_n. When B has full
// row rank an exact solution exists for every harmonic, G U = 2 e_n in modal coordinates:
// U_n = B'^+ (2 e_n / d_n), with one factorisation of B'. Otherwise (fewer inputs than
// states) each harmonic is an N x m least-squares problem in the state norm.
Eigen::MatrixXcd ExactForcing(const ModalTransfer& g, const Eigen::MatrixXcd& target, int harmonics,
                              int* rank) {
  const Eigen::Index n = g.xt.rows();
  const Eigen::Index m = g.bprime.cols();
  Eigen::MatrixXcd u(m, harmonics);
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXcd> cod(g.bprime);
  *rank = static_cast<int>(cod.rank());
  if (cod.rank() == n) {
    for (int k = 0; k < harmonics; ++k) {
      Eigen::VectorXcd rhs = Eigen::VectorXcd::Zero(n);
      rhs(k) = 2.0 / g.Resolvent(k)(k);
      u.col(k) = cod.solve(rhs);
    }
    return u;
  }
  for (int k = 0; k < harmonics; ++k) {
    const Eigen::MatrixXcd response = g.xt * (g.Resolvent(k).asDiagonal() * g.bprime);  // X~ G(jnw)
    u.col(k) = response.completeOrthogonalDecomposition().solve(target.col(k));
  }
  return u;
}

void Forcing(SpecifyResult* r, const Eigen::MatrixXcd& xt, const Eigen::VectorXcd& lt) {
  const Eigen::Index m = r->input_matrix.cols();
  const int h = r->harmonics;
  const Eigen::MatrixXcd bprime = xt.partialPivLu().solve(r->input_matrix.cast<cd>());
  const ModalTransfer g{xt, bprime, lt, r->omega};
  const Eigen::MatrixXcd target = 2.0 * r->x;  // F_n = 2 X_n (eq. 45, 52)
  r->modal_gain.resize(h, m);
  ForcingSolution exact, approx;
  exact.phasors = ExactForcing(g, target, h, &r->input_rank);
  r->modal_forcing = r->input_rank == r->states;
  approx.phasors.resize(m, h);
  for (int k = 0; k < h; ++k) {
    // eq. 55: only the resonant mode, G_n(jnw) U_n = 2 (minimum-norm for several inputs).
    const Eigen::RowVectorXcd gn = g.Resolvent(k)(k) * bprime.row(k);
    r->modal_gain.row(k) = gn;
    const double g2 = gn.squaredNorm();
    approx.phasors.col(k) = g2 > 0 ? Eigen::VectorXcd(2.0 * gn.adjoint() / g2) : Eigen::VectorXcd::Zero(m);
  }
  r->exact = Fidelity(exact, g, target);
  r->approx = Fidelity(approx, g, target);
}

void FourierFidelity(const SpecifyProblem& p, SpecifyResult* r) {
  const Eigen::Index nt = static_cast<Eigen::Index>(p.trajectories.size());
  r->fourier_fidelity.resize(nt);
  r->fourier_rms.resize(nt);
  for (Eigen::Index i = 0; i < nt; ++i) {
    Eigen::VectorXd times, desired;
    DesiredSamples(p.trajectories[i], p.period, kFidelitySamples, &times, &desired);
    desired.array() -= r->dc(i);
    const Eigen::VectorXd fr = FourierRepresentation(r->fourier.row(i) / 2.0, p.period, times).row(0).transpose();
    r->fourier_fidelity(i) = sim::Correlation(fr, desired);
    const double rms = desired.norm();
    r->fourier_rms(i) = rms > 0 ? (fr - desired).norm() / rms : 0.0;
  }
}

}  // namespace

void CheckSpecification(const SpecifyProblem& p) {
  if (p.trajectories.empty()) {
    throw JobError(ErrorCode::kInvalidSpec, "/spec/trajectories", "/spec/trajectories: must not be empty");
  }
  const int states = StateCount(p);
  CheckHarmonics(p, states, p.harmonics > 0 ? p.harmonics : states / 2);
}

SpecifyResult Specify(const SpecifyProblem& p) {
  CheckSpecification(p);
  SpecifyResult r;
  r.states = StateCount(p);
  r.harmonics = p.harmonics > 0 ? p.harmonics : r.states / 2;
  r.omega = 2.0 * std::numbers::pi / p.period;

  const Eigen::Index nt = static_cast<Eigen::Index>(p.trajectories.size());
  Eigen::MatrixXcd c(nt, r.harmonics);
  r.dc.resize(nt);
  for (Eigen::Index i = 0; i < nt; ++i) {
    c.row(i) = FourierCoefficients(p.trajectories[i], p.period, r.harmonics).transpose();
    r.dc(i) = Mean(p.trajectories[i], p.period);  // reported, then dropped (eq. 36, a_0 = 0)
  }
  r.fourier = 2.0 * c;  // F = a - j b
  r.lambda = HarmonicEigenvalues(p.period, p.zeta, r.harmonics);
  r.x = CompleteEigenvectors(p, c, r.lambda, r.states);  // eq. 46: X = F / 2

  Eigen::MatrixXcd xt(r.states, 2 * r.harmonics);  // eq. 44
  xt << r.x, r.x.conjugate();
  Eigen::VectorXcd lt(2 * r.harmonics);
  lt << r.lambda, r.lambda.conjugate();
  CheckConditioning(p, xt, &r.condition);

  r.input_matrix = p.input_matrix.size() == 0 ? Eigen::MatrixXd::Identity(r.states, r.states) : p.input_matrix;
  if (r.input_matrix.rows() != r.states) {
    throw JobError(ErrorCode::kInvalidSpec, "/spec/inputs",
                   "/spec/inputs: the input matrix has " + std::to_string(r.input_matrix.rows()) +
                       " rows, the specification has N = " + std::to_string(r.states) + " states");
  }
  FourierFidelity(p, &r);

  r.complete = 2 * r.harmonics == r.states;
  if (!r.complete) return r;

  // eq. 42: A~ = X~ Lambda~ X~^-1, solved as X~^T A~^T = (X~ Lambda~)^T.
  Eigen::MatrixXcd xl = xt * lt.asDiagonal();
  Eigen::MatrixXcd ac = xt.transpose().partialPivLu().solve(xl.transpose()).transpose();
  const double scale = std::max(1.0, ac.real().cwiseAbs().maxCoeff());
  r.imag_residual = ac.imag().cwiseAbs().maxCoeff() / scale;
  if (!(r.imag_residual <= p.real_tolerance)) {
    throw JobError(ErrorCode::kNotReal, "/spec/real_tolerance",
                   "X Lambda X^-1 has imaginary parts up to " + Fmt(r.imag_residual) +
                       " (relative), above /spec/real_tolerance = " + Fmt(p.real_tolerance));
  }
  r.a = ac.real();

  Eigen::VectorXcd eig = Eigen::EigenSolver<Eigen::MatrixXd>(r.a, false).eigenvalues();
  auto match = MatchEigenvalues(lt, eig);
  r.eigenvalues.resize(lt.size());
  for (Eigen::Index i = 0; i < lt.size(); ++i) {
    r.eigenvalues(i) = eig(match[static_cast<std::size_t>(i)]);
    r.eigen_error = std::max(r.eigen_error, std::abs(r.eigenvalues(i) - lt(i)) / std::abs(lt(i)));
  }
  Forcing(&r, xt, lt);
  return r;
}

sim::SinusoidalInput ForcingInput(const ForcingSolution& f, double omega) {
  sim::SinusoidalInput u;
  for (Eigen::Index n = 0; n < f.phasors.cols(); ++n) u.push_back({double(n + 1) * omega, f.phasors.col(n)});
  return u;
}

}  // namespace modeshaper::spec
