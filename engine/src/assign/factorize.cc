// Dual-Domain Eigenstate Factorization, the four steps of section III: compile the equations,
// eliminate direct assignments (Figure 23's fill of eigenvector elements), check the rank and
// augment, then Newton's method (eq. 84-85) with a backtracking line search.
#include <chrono>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "assign/block_null_space.h"
#include "assign/dual_domain_system.h"
#include "modeshaper/assignment.h"
#include "modeshaper/error.h"
#include "modeshaper/job.h"

namespace modeshaper::assign {
namespace {

using cd = std::complex<double>;
using Clock = std::chrono::steady_clock;

constexpr double kRepeatedTolerance = 1e-9;   // relative distance of two eigenvalues
// A candidate row of the orthonormal null-space basis Z is implied when its component outside
// the rows already taken is below kSelectionTolerance of the largest row of Z. Relative to
// the largest row, not absolute: row sizes shrink like sqrt(d / columns) as N grows. The
// smallest such component bounds the conditioning of the fill (sigma_min of the taken rows).
constexpr double kSelectionTolerance = 1e-7;
// Figure 23's order is kept while the taken rows of Z stay well conditioned (sigma_min of the
// square block above kMinFillSigma); else the fill is redone with threshold pivoting: an
// element is taken only if its residual is at least kPivotThreshold of the largest residual
// among the elements after it (weak ones are deferred, used only if the count is not met).
// Random mass chains from N ~ 40 need it: their localised modes make the first elements of a
// far-away mode nearly irrelevant, and the plain order leaves the Jacobian singular at the root.
constexpr double kPivotThreshold = 0.1;
constexpr double kMinFillSigma = 1e-8;
constexpr double kArmijo = 1e-4;
constexpr double kMinAlpha = 1.0 / 1024 / 1024;
constexpr double kDivergedNorm = 1e12;
constexpr double kMaxConditionForStart = 1e12;
// Levenberg-Marquardt (the globalisation where Newton's step is missing or the line search
// stalls): mu relative to More's scaling D = column norms of J, so kLmInitialMu is scale-free.
constexpr double kLmInitialMu = 1e-3;
constexpr double kLmMaxMu = 1e16;         // above: LM cannot lower |h| (a local minimum)
constexpr double kLmBackToNewtonMu = 1e-6;
constexpr int kLmMaxSwitches = 4;          // Newton -> LM hand-overs before LM stays
constexpr double kLmShortStep = 1.0 / 64;  // accepted Newton step lengths below this hand over to LM
constexpr double kLmScaleFloor = 1e-12;   // D entries below this share of the largest are raised
// A crawl is not convergence: when kLmStallWindow accepted LM steps in a row lowered the
// residual by less than kLmStallFactor, the run stops (diverged) instead of spending minutes
// (N = 100 from the nominal start fell ~1 % per 2 s step) until the iteration limit.
constexpr int kLmStallWindow = 20;
constexpr double kLmStallFactor = 10.0;

std::string Num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace

void CheckProblem(const DualDomainProblem& p) {
  const int n = p.structure.n;
  if (n % 2 != 0) {
    throw JobError(ErrorCode::kOddStateCount, "/spec/model",
                   "/spec/model: N = " + std::to_string(n) +
                       " states; Dual-Domain Eigenstate Factorization sets every eigenvalue as a conjugate "
                       "pair, so N must be even (use the optimize job, which leaves eigenvalues free, for odd N)");
  }
  if (p.eigenvalues.size() != n / 2) {
    throw JobError(ErrorCode::kInvalidSpec, "/spec/eigenvalues",
                   "/spec/eigenvalues: has " + std::to_string(p.eigenvalues.size()) + " entries, N/2 = " +
                       std::to_string(n / 2) + " are needed (one per conjugate pair)");
  }
  Eigen::VectorXcd all(n);
  all << p.eigenvalues, p.eigenvalues.conjugate();
  for (int a = 0; a < n; ++a) {
    if (!std::isfinite(all(a).real()) || !std::isfinite(all(a).imag())) {
      throw JobError(ErrorCode::kNonFinite, "/spec/eigenvalues/" + std::to_string(a % (n / 2)), "/spec/eigenvalues: not finite");
    }
    for (int b = a + 1; b < n; ++b) {
      if (std::abs(all(a) - all(b)) <= kRepeatedTolerance * std::max(1.0, std::abs(all(a)))) {
        const int k = b % (n / 2);
        const std::string path = "/spec/eigenvalues/" + std::to_string(k);
        throw JobError(ErrorCode::kRepeatedEigenvalues, path,
                       path + " = " + Num(all(b).real()) + (all(b).imag() < 0 ? "" : "+") + Num(all(b).imag()) +
                           "j repeats another eigenvalue (or is real, so equal to its own conjugate); the method "
                           "needs N distinct eigenvalues in conjugate pairs");
      }
    }
  }
  if (p.eigenvectors.rows() != n || p.eigenvectors.cols() == 0 || p.eigenvectors.cols() > n / 2) {
    throw JobError(ErrorCode::kInvalidSpec, "/spec/eigenvectors",
                   "/spec/eigenvectors: must be N x H with N = " + std::to_string(n) + " and 1 <= H <= N/2, got " +
                       std::to_string(p.eigenvectors.rows()) + " x " + std::to_string(p.eigenvectors.cols()));
  }
  if (!p.eigenvectors.allFinite()) throw JobError(ErrorCode::kNonFinite, "/spec/eigenvectors", "/spec/eigenvectors: not finite");
  for (Eigen::Index k = 0; k < p.eigenvectors.cols(); ++k) {
    if (p.eigenvectors.col(k).norm() < 1e-300) {
      throw JobError(ErrorCode::kZeroEigenvector, "/spec/eigenvectors",
                     "/spec/eigenvectors: column " + std::to_string(k + 1) + " is zero; an eigenvector must not vanish");
    }
  }
  if (p.magnitudes == Magnitudes::kGiven) {
    if (p.gamma.size() != n / 2) throw JobError(ErrorCode::kInvalidSpec, "/spec/magnitudes", "/spec/magnitudes: needs N/2 values");
    for (Eigen::Index k = 0; k < p.gamma.size(); ++k)
      if (!(p.gamma(k) > 0) || !std::isfinite(p.gamma(k)))
        throw JobError(ErrorCode::kInvalidSpec, "/spec/magnitudes/" + std::to_string(k), "/spec/magnitudes/" + std::to_string(k) + ": must be > 0");
  }
  const int dof = static_cast<int>(p.structure.free.size()) - static_cast<int>(p.structure.equality.rows());
  if (dof < n) {
    throw JobError(ErrorCode::kInconsistentConstraints, "/spec/model",
                   "/spec/model: A~ has " + std::to_string(dof) + " free directions (" + std::to_string(p.structure.free.size()) +
                       " free entries - " + std::to_string(p.structure.equality.rows()) +
                       " independent equalities), fewer than the N = " + std::to_string(n) +
                       " eigenvalue conditions; free more entries or use optimize");
  }
}

namespace {

// Least-squares projection of t onto {a : a_fixed = values, E a_free = rhs}.
Eigen::MatrixXd Project(const AffineStructure& s, const Eigen::MatrixXd& t) {
  Eigen::MatrixXd a = s.values;
  Eigen::VectorXd tf(static_cast<Eigen::Index>(s.free.size()));
  for (std::size_t f = 0; f < s.free.size(); ++f) tf(static_cast<Eigen::Index>(f)) = t(s.free[f] / s.n, s.free[f] % s.n);
  if (s.equality.rows() > 0) {
    const Eigen::MatrixXd eet = s.equality * s.equality.transpose();
    tf += s.equality.transpose() * eet.ldlt().solve(s.rhs - s.equality * tf);
  }
  for (std::size_t f = 0; f < s.free.size(); ++f) a(s.free[f] / s.n, s.free[f] % s.n) = tf(static_cast<Eigen::Index>(f));
  return a;
}

Eigen::MatrixXcd Targets(const DualDomainProblem& p) {
  Eigen::MatrixXcd t = p.eigenvectors;
  for (Eigen::Index k = 0; k < t.cols(); ++k) {
    if (p.magnitudes == Magnitudes::kUnit) t.col(k).normalize();
    if (p.magnitudes == Magnitudes::kGiven) t.col(k) *= p.gamma(k) / t.col(k).norm();
  }
  return t;
}

Eigen::MatrixXd InitialA(const DualDomainProblem& p, const Eigen::MatrixXcd& targets) {
  const int n = p.structure.n;
  if (p.initial_a.size() > 0) return Project(p.structure, p.initial_a);
  if (targets.cols() == n / 2) {
    Eigen::MatrixXcd xt(n, n);
    xt << targets, targets.conjugate();
    Eigen::VectorXcd l(n);
    l << p.eigenvalues, p.eigenvalues.conjugate();
    Eigen::JacobiSVD<Eigen::MatrixXcd> svd(xt);
    const double cond = svd.singularValues()(0) / svd.singularValues()(n - 1);
    if (std::isfinite(cond) && cond < kMaxConditionForStart) {
      const Eigen::MatrixXcd a = xt * l.asDiagonal() * xt.inverse();  // eq. 42
      return Project(p.structure, a.real());
    }
  }
  return p.structure.values;
}

// Packs the start: targets for the specified modes, eigenvectors of A0 for the rest.
Eigen::VectorXd InitialY(const DualDomainSystem& sys, const DualDomainProblem& p, const Eigen::MatrixXcd& targets,
                         const Eigen::MatrixXd& a0) {
  const int n = sys.n();
  Eigen::VectorXd y = Eigen::VectorXd::Zero(sys.size());
  Eigen::MatrixXcd x(n, n / 2);
  x.leftCols(targets.cols()) = targets;
  if (targets.cols() < n / 2) {
    Eigen::ComplexEigenSolver<Eigen::MatrixXcd> es(a0.cast<cd>());
    const Eigen::VectorXcd rest = p.eigenvalues.tail(n / 2 - targets.cols());
    const auto match = MatchEigenvalues(rest, es.eigenvalues());
    for (Eigen::Index k = 0; k < rest.size(); ++k) {
      Eigen::VectorXcd v = es.eigenvectors().col(match[static_cast<std::size_t>(k)]).normalized();
      if (p.magnitudes == Magnitudes::kGiven) v *= p.gamma(targets.cols() + k);
      x.col(targets.cols() + k) = v;
    }
  }
  for (int k = 0; k < n / 2; ++k) {
    y(sys.LambdaRe(k)) = p.eigenvalues(k).real();
    y(sys.LambdaIm(k)) = p.eigenvalues(k).imag();
    for (int i = 0; i < n; ++i) {
      y(sys.XRe(k, i)) = x(i, k).real();
      y(sys.XIm(k, i)) = x(i, k).imag();
    }
    y(sys.Gamma(k)) = y(sys.Gamma(k + n / 2)) = x.col(k).norm();
  }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) y(sys.Entry(i, j)) = a0(i, j);
  return y;
}

struct Candidate {
  EigenvectorElement element;
  int index = 0;  // into y
};

// Figure 23: every element of eigenvector 1 (real part, then imaginary), then eigenvector 2...
std::vector<Candidate> FillOrder(const DualDomainSystem& sys, const Eigen::MatrixXcd& targets) {
  std::vector<Candidate> out;
  for (int k = 0; k < targets.cols(); ++k)
    for (int part = 0; part < 2; ++part)
      for (int i = 0; i < sys.n(); ++i) {
        Candidate c;
        c.element = {k, i, part == 1, part == 1 ? targets(i, k).imag() : targets(i, k).real()};
        c.index = part == 1 ? sys.XIm(k, i) : sys.XRe(k, i);
        out.push_back(c);
      }
  return out;
}

class Selection {
 public:
  Selection(DualDomainSystem* sys, const std::vector<Candidate>& order, FactorizeReport* r)
      : sys_(sys), order_(order), r_(r) {}

  // Assigns elements in fill order until the count matches, skipping each element whose row
  // of the null-space basis Z is spanned by the rows already taken: it is implied by the
  // equations and the earlier assignments, and assigning it would make the Jacobian singular.
  // Z comes from the block structure of J (block_null_space.h), so a row-rank deficient J
  // (dependent equations) yields a larger Z and the fill assigns enough elements in one pass.
  void Fill(const Eigen::VectorXd& y, double tolerance, assign::Fill mode) {
    if (mode == assign::Fill::kLiteral) {
      const int count = sys_->columns() - sys_->equations();
      for (next_ = 0; next_ < order_.size() && static_cast<int>(r_->assigned.size()) < count; ++next_) {
        sys_->SetDirect(order_[next_].index, true);
        r_->assigned.push_back(order_[next_].element);
      }
      return;
    }
    Greedy(y, tolerance, &r_->assigned, &r_->implied);
  }

  // Section III.3: when the square system is still column-rank deficient (literal fill, or a
  // deficiency only SPQR sees), the further elements come from one null-space basis of the
  // reduced Jacobian, greedily in fill order, instead of one SPQR factorisation per candidate.
  // The SPQR rank of the final Jacobian is what the report states.
  bool Augment(const Eigen::VectorXd& y, double tolerance, double rank_tolerance) {
    RankInfo rank = SparseQrRank(sys_->Jacobian(y), rank_tolerance);
    if (rank.rank < sys_->columns() && next_ < order_.size()) {
      std::vector<EigenvectorElement> skipped;
      Greedy(y, tolerance, &r_->augmented, &skipped);
      rank = SparseQrRank(sys_->Jacobian(y), rank_tolerance);
    }
    r_->jacobian_rank = static_cast<int>(rank.rank);
    r_->jacobian_cols = sys_->columns();
    r_->rank_tolerance_used = rank.tolerance;
    return rank.rank == sys_->columns();
  }

 private:
  // Walks the candidates from next_ and takes each whose row of Z is independent (relative
  // residual above kSelectionTolerance) of the rows taken, until Z's columns are used up.
  void Greedy(const Eigen::VectorXd& y, double tolerance, std::vector<EigenvectorElement>* taken_list,
              std::vector<EigenvectorElement>* implied_list) {
    const BlockNullSpace ns = ComputeBlockNullSpace(*sys_, sys_->Jacobian(y), y, tolerance, true);
    const Eigen::MatrixXd& z = ns.z;
    const Eigen::Index d = z.cols();
    if (d == 0 || next_ >= order_.size()) return;
    const std::size_t first = next_;
    std::vector<EigenvectorElement> taken_plain, implied_plain;
    std::vector<int> chosen = Pass(z, first, 0.0, &taken_plain, &implied_plain);
    if (static_cast<Eigen::Index>(chosen.size()) == d && SigmaMin(z, chosen) < kMinFillSigma) {
      const std::size_t plain_next = next_;
      next_ = first;
      std::vector<EigenvectorElement> taken_piv, implied_piv;
      std::vector<int> pivoted = Pass(z, first, kPivotThreshold, &taken_piv, &implied_piv);
      if (static_cast<Eigen::Index>(pivoted.size()) == d && SigmaMin(z, pivoted) > SigmaMin(z, chosen)) {
        chosen = std::move(pivoted);
        taken_plain = std::move(taken_piv);
        implied_plain = std::move(implied_piv);
        r_->fill_pivoted = true;
      } else {
        next_ = plain_next;
      }
    }
    taken_list->insert(taken_list->end(), taken_plain.begin(), taken_plain.end());
    implied_list->insert(implied_list->end(), implied_plain.begin(), implied_plain.end());
    for (int k : chosen) sys_->SetDirect(order_[static_cast<std::size_t>(k)].index, true);
  }

  double SigmaMin(const Eigen::MatrixXd& z, const std::vector<int>& chosen) const {
    Eigen::MatrixXd zs(static_cast<Eigen::Index>(chosen.size()), z.cols());
    for (std::size_t k = 0; k < chosen.size(); ++k)
      zs.row(static_cast<Eigen::Index>(k)) = z.row(sys_->column(order_[static_cast<std::size_t>(chosen[k])].index));
    const Eigen::VectorXd sv = Eigen::BDCSVD<Eigen::MatrixXd>(zs).singularValues();
    return sv.size() == 0 ? 0.0 : sv(sv.size() - 1);
  }

  // One greedy pass from `first` (pivot = 0: Figure 23's order as is). Returns the positions in
  // order_ taken; sets next_ past the last candidate visited.
  std::vector<int> Pass(const Eigen::MatrixXd& z, std::size_t first, double pivot, std::vector<EigenvectorElement>* taken_list,
                        std::vector<EigenvectorElement>* implied_list) {
    const Eigen::Index d = z.cols();
    const auto mc = static_cast<Eigen::Index>(order_.size() - first);
    // Candidate rows of Z; their residual norms against the rows taken are downdated (the
    // new direction q is orthogonal to the earlier ones, so z_i . q is the residual's share).
    Eigen::MatrixXd zc(mc, d);
    for (Eigen::Index i = 0; i < mc; ++i) zc.row(i) = z.row(sys_->column(order_[first + static_cast<std::size_t>(i)].index));
    Eigen::VectorXd norm2 = zc.rowwise().squaredNorm();
    const double largest = std::sqrt(norm2.maxCoeff());
    Eigen::MatrixXd basis(d, d);
    Eigen::Index taken = 0;
    std::vector<int> chosen;
    std::vector<char> state(static_cast<std::size_t>(mc), 0);  // 1 taken, 2 implied, 3 deferred
    auto residual = [&](Eigen::Index i) {
      Eigen::VectorXd v = zc.row(i).transpose();
      for (int pass = 0; pass < 2; ++pass) v -= basis.leftCols(taken) * (basis.leftCols(taken).transpose() * v);
      return v;
    };
    auto take = [&](Eigen::Index i, const Eigen::VectorXd& v) {
      const Eigen::VectorXd q = v.normalized();
      basis.col(taken++) = q;
      if (pivot > 0 && i + 1 < mc) norm2.tail(mc - i - 1) -= (zc.bottomRows(mc - i - 1) * q).cwiseAbs2();
      state[static_cast<std::size_t>(i)] = 1;
      chosen.push_back(static_cast<int>(first + static_cast<std::size_t>(i)));
    };
    Eigen::Index i = 0;
    for (; i < mc && taken < d; ++i) {
      const Eigen::VectorXd v = residual(i);
      const double ni = v.norm();
      if (ni <= kSelectionTolerance * largest) {
        state[static_cast<std::size_t>(i)] = 2;
      } else if (pivot > 0 && ni < pivot * std::sqrt(std::max(ni * ni, norm2.tail(mc - i).maxCoeff()))) {
        state[static_cast<std::size_t>(i)] = 3;  // independent but weak: a later element pins more
      } else {
        take(i, v);
      }
    }
    next_ = first + static_cast<std::size_t>(i);
    for (Eigen::Index k = 0; k < i && taken < d; ++k) {  // the weak ones, if the strong did not suffice
      if (state[static_cast<std::size_t>(k)] != 3) continue;
      const Eigen::VectorXd v = residual(k);
      if (v.norm() > kSelectionTolerance * largest) take(k, v);
    }
    for (Eigen::Index k = 0; k < i; ++k) {
      const EigenvectorElement& e = order_[first + static_cast<std::size_t>(k)].element;
      if (state[static_cast<std::size_t>(k)] == 1) taken_list->push_back(e);
      else implied_list->push_back(e);
    }
    return chosen;
  }

  DualDomainSystem* sys_;
  const std::vector<Candidate>& order_;
  FactorizeReport* r_;
  std::size_t next_ = 0;
};

double MaxAbs(const Eigen::VectorXd& v) { return v.size() == 0 ? 0.0 : v.cwiseAbs().maxCoeff(); }

// Levenberg-Marquardt step with More's scaling: min ||J d + h||^2 + mu ||D d||^2, solved as the
// least-squares problem [J; sqrt(mu) D] d = [-h; 0] by SPQR. The stacked matrix has full column
// rank for mu > 0, so the step exists where J is singular or rank deficient.
LinearSolve LevenbergMarquardtStep(const SparseMatrix& j, const Eigen::VectorXd& h, const Eigen::VectorXd& d, double mu) {
  const Eigen::Index m = j.rows(), n = j.cols();
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<std::size_t>(j.nonZeros() + n));
  for (int k = 0; k < j.outerSize(); ++k)
    for (SparseMatrix::InnerIterator it(j, k); it; ++it) t.emplace_back(static_cast<int>(it.row()), static_cast<int>(it.col()), it.value());
  const double s = std::sqrt(mu);
  for (Eigen::Index c = 0; c < n; ++c) t.emplace_back(static_cast<int>(m + c), static_cast<int>(c), s * d(c));
  SparseMatrix aug(m + n, n);
  aug.setFromTriplets(t.begin(), t.end());
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(m + n);
  rhs.head(m) = -h;
  return SolveLinear(aug, rhs, LinearSolver::kSparseQr, 0.0);
}

// eq. 84-85: Newton steps with Armijo backtracking; where the Newton step does not exist (J
// singular to round-off) or the line search stalls, Levenberg-Marquardt steps (gain-ratio
// update of mu, Nielsen's rule) take over, and Newton is tried again once mu is small (the LM
// step is then the Newton step).
void Newton(const DualDomainSystem& sys, const FactorizeOptions& o, LinearSolver method, const JobContext* ctx,
            Eigen::VectorXd* y, FactorizeReport* r) {
  Eigen::VectorXd h = sys.Residual(*y);
  bool used_set = false;
  bool lm = false;
  double mu = kLmInitialMu, nu = 2;
  Eigen::VectorXd scale_d;  // More's D: running maximum of J's column norms
  std::vector<double> lm_residuals;  // residual after each accepted LM step since the last Newton step
  auto at_tolerance = [&](const Eigen::VectorXd& yy, double res) {
    return res <= o.residual_tolerance * std::max(1.0, MaxAbs(sys.A(yy).reshaped()));
  };
  auto done = [&](double moved, int it, const char* how) {
    if (moved < o.step_tolerance && at_tolerance(*y, MaxAbs(h))) {
      r->status = SolveStatus::kConverged;
      r->message = "parameter change " + Num(moved) + " < " + Num(o.step_tolerance) + " after " + std::to_string(it + 1) +
                   " iterations (" + std::to_string(r->newton_steps) + " Newton, " + std::to_string(r->lm_steps) +
                   " Levenberg-Marquardt steps; last " + how + ")";
      return true;
    }
    return false;
  };
  for (int it = 0; it < o.max_iterations; ++it) {
    if (ctx != nullptr && ctx->ShouldStop()) {
      r->status = ctx->Cancelled() ? SolveStatus::kCancelled : SolveStatus::kTimedOut;
      r->message = "stopped at iteration " + std::to_string(it);
      return;
    }
    const double res = MaxAbs(h);
    const SparseMatrix j = sys.Jacobian(*y);
    const double phi0 = h.squaredNorm();
    if (!lm) {
      // The rank was checked (with rank_tolerance) before the iteration; here only a matrix
      // singular to round-off stops the Newton step.
      const LinearSolve step = SolveLinear(j, -h, method, 0.0);
      if (!used_set || step.used != LinearSolver::kSparseLu) r->linear_solver_used = ToString(step.used);
      used_set = true;
      if (!step.ok && at_tolerance(*y, res)) {
        // At a root whose eigenvector phases are not all pinned by assigned elements the
        // solutions form a continuum (x_k -> e^{j theta} x_k): A~ is determined, the step is not.
        r->status = SolveStatus::kConverged;
        r->message = "residual " + Num(res) + " at tolerance; the Jacobian is singular at the root (an eigenvector phase "
                     "left free), so the parameter-change criterion was not evaluated";
        return;
      }
      if (!step.ok && !o.levenberg_marquardt) {
        r->status = SolveStatus::kSingular;
        r->message = "the Jacobian became singular at iteration " + std::to_string(it) + " (residual " + Num(res) + ")";
        return;
      }
      if (step.ok) {
        if (MaxAbs(step.x) < o.step_tolerance && at_tolerance(*y, res)) {
          // Already at a root: the full step is round-off, which a line search could not shrink
          // ||h|| below, so it is taken without one.
          sys.Step(y, step.x, 1.0);
          r->iterations.push_back({it + 1, res, MaxAbs(step.x), 1.0, false, 0.0});
          ++r->newton_steps;
          r->status = SolveStatus::kConverged;
          r->message = "parameter change " + Num(MaxAbs(step.x)) + " < " + Num(o.step_tolerance) + " after " +
                       std::to_string(it + 1) + " iterations (" + std::to_string(r->newton_steps) + " Newton, " +
                       std::to_string(r->lm_steps) + " Levenberg-Marquardt steps)";
          return;
        }
        double alpha = 1.0;
        Eigen::VectorXd trial = *y;
        sys.Step(&trial, step.x, alpha);
        Eigen::VectorXd ht = sys.Residual(trial);
        auto sufficient = [&] { return ht.allFinite() && ht.squaredNorm() <= (1 - 2 * kArmijo * alpha) * phi0; };
        while (o.line_search && !sufficient() && alpha > kMinAlpha) {
          alpha /= 2;
          trial = *y;
          sys.Step(&trial, step.x, alpha);
          ht = sys.Residual(trial);
        }
        const bool stalled = o.line_search && !sufficient() && ht.allFinite() && ht.squaredNorm() > phi0;
        const bool blown = !ht.allFinite() || MaxAbs(trial) > kDivergedNorm;
        if (!stalled && !blown) {
          const double moved = alpha * MaxAbs(step.x);
          r->iterations.push_back({it + 1, res, moved, alpha, false, 0.0});
          ++r->newton_steps;
          lm_residuals.clear();
          *y = trial;
          h = ht;
          if (done(moved, it, "Newton")) return;
          // A step cut this short means the Newton direction is poor here (near-singular J
          // far from the root); Levenberg-Marquardt continues.
          if (o.levenberg_marquardt && alpha < kLmShortStep && r->switches_to_lm < kLmMaxSwitches) {
            lm = true;
            ++r->switches_to_lm;
            nu = 2;
          }
          continue;
        }
        if (stalled && at_tolerance(*y, res)) {
          // At a root already: round-off in an ill-conditioned step, not a stall.
          r->status = SolveStatus::kConverged;
          r->message = "residual " + Num(res) + " at tolerance; no step reduced it further (round-off level), so the "
                       "parameter-change criterion was not evaluated";
          return;
        }
        if (!o.levenberg_marquardt) {
          r->iterations.push_back({it + 1, res, alpha * MaxAbs(step.x), alpha, false, 0.0});
          r->status = SolveStatus::kDiverged;
          r->message = blown ? "the iterate became non-finite or exceeded " + Num(kDivergedNorm) + " at iteration " +
                                   std::to_string(it + 1)
                             : "line search stalled at residual " + Num(res) + ": a local minimum of |h|, not a root";
          return;
        }
      }
      // Newton step missing, stalled or blown up: Levenberg-Marquardt from here.
      lm = true;
      ++r->switches_to_lm;
      nu = 2;
    }
    // Levenberg-Marquardt: try steps, raising mu until the gain ratio is positive.
    Eigen::VectorXd norms(j.cols());
    for (int k = 0; k < j.outerSize(); ++k) norms(k) = j.col(k).norm();
    if (scale_d.size() == 0) scale_d = Eigen::VectorXd::Zero(j.cols());
    scale_d = scale_d.cwiseMax(norms);
    const double floor = std::max(kLmScaleFloor * scale_d.maxCoeff(), 1e-300);
    const Eigen::VectorXd dd = scale_d.cwiseMax(floor);
    bool accepted = false;
    Eigen::VectorXd trial, ht, step_x;
    while (mu <= kLmMaxMu) {
      const LinearSolve step = LevenbergMarquardtStep(j, h, dd, mu);
      if (step.ok) {
        trial = *y;
        sys.Step(&trial, step.x, 1.0);
        ht = sys.Residual(trial);
        const double predicted = phi0 - (j * step.x + h).squaredNorm();
        const double actual = ht.allFinite() ? phi0 - ht.squaredNorm() : -1.0;
        if (predicted > 0 && actual > 0 && MaxAbs(trial) <= kDivergedNorm) {
          const double rho = actual / predicted;  // gain ratio
          mu *= std::max(1.0 / 3, 1 - std::pow(2 * rho - 1, 3));
          nu = 2;
          step_x = step.x;
          accepted = true;
          break;
        }
      }
      ++r->lm_rejected;
      mu *= nu;
      nu *= 2;
    }
    if (!accepted) {
      if (at_tolerance(*y, res)) {
        r->status = SolveStatus::kConverged;
        r->message = "residual " + Num(res) + " at tolerance; no Levenberg-Marquardt step reduced it further (round-off "
                     "level), so the parameter-change criterion was not evaluated";
        return;
      }
      r->status = SolveStatus::kDiverged;
      r->message = "Levenberg-Marquardt stalled at residual " + Num(res) + " (mu > " + Num(kLmMaxMu) +
                   "): a local minimum of |h|, not a root";
      return;
    }
    const double moved = MaxAbs(step_x);
    r->iterations.push_back({it + 1, res, moved, 1.0, true, mu});
    ++r->lm_steps;
    *y = trial;
    h = ht;
    if (done(moved, it, "Levenberg-Marquardt")) return;
    lm_residuals.push_back(MaxAbs(h));
    const std::size_t m = lm_residuals.size();
    if (m > static_cast<std::size_t>(kLmStallWindow) &&
        lm_residuals[m - 1 - kLmStallWindow] < kLmStallFactor * lm_residuals[m - 1] && !at_tolerance(*y, MaxAbs(h))) {
      r->status = SolveStatus::kDiverged;
      r->message = "Levenberg-Marquardt crawling: the residual fell only from " + Num(lm_residuals[m - 1 - kLmStallWindow]) +
                   " to " + Num(lm_residuals[m - 1]) + " over the last " + std::to_string(kLmStallWindow) +
                   " steps (" + std::to_string(r->newton_steps) + " Newton, " + std::to_string(r->lm_steps) +
                   " Levenberg-Marquardt steps); try another start";
      return;
    }
    // Small mu: the LM step is (nearly) the Gauss-Newton step; Newton's cheaper square solve
    // takes over again (a few times at most, in case it keeps failing).
    if (mu < kLmBackToNewtonMu && r->switches_to_lm < kLmMaxSwitches) lm = false;
  }
  r->status = SolveStatus::kIterationLimit;
  r->message = "no convergence in " + std::to_string(o.max_iterations) + " iterations (residual " + Num(MaxAbs(h)) + "; " +
               std::to_string(r->newton_steps) + " Newton, " + std::to_string(r->lm_steps) + " Levenberg-Marquardt steps)";
}

void Verify(const DualDomainProblem& p, const Eigen::MatrixXcd& targets, FactorizeReport* r) {
  const int n = p.structure.n;
  Eigen::EigenSolver<Eigen::MatrixXd> es(r->a);
  if (es.info() != Eigen::Success) {
    r->eigenvalue_error = std::numeric_limits<double>::infinity();
    return;
  }
  Eigen::VectorXcd want(n);
  want << p.eigenvalues, p.eigenvalues.conjugate();
  const auto match = MatchEigenvalues(want, es.eigenvalues());
  r->computed_eigenvalues.resize(n);
  r->eigenvalue_error = 0;
  for (int k = 0; k < n; ++k) {
    r->computed_eigenvalues(k) = es.eigenvalues()(match[static_cast<std::size_t>(k)]);
    r->eigenvalue_error = std::max(r->eigenvalue_error, std::abs(r->computed_eigenvalues(k) - want(k)) / std::max(1.0, std::abs(want(k))));
  }
  const Eigen::MatrixXcd v = es.eigenvectors();
  Eigen::MatrixXcd aligned(n, n / 2);
  for (int k = 0; k < n / 2; ++k) {
    const Eigen::VectorXcd vk = v.col(match[static_cast<std::size_t>(k)]);
    const cd c = vk.dot(r->eigenvectors.col(k)) / vk.squaredNorm();  // best complex scale onto the solution
    aligned.col(k) = c * vk;
  }
  r->assigned_element_error = 0;
  for (const auto* list : {&r->assigned, &r->augmented})
    for (const auto& e : *list) {
      const cd z = aligned(e.state, e.mode);
      r->assigned_element_error = std::max(r->assigned_element_error, std::abs((e.imag ? z.imag() : z.real()) - e.value));
    }
  r->target_match.resize(targets.cols());
  for (Eigen::Index k = 0; k < targets.cols(); ++k)
    r->target_match(k) = std::abs(aligned.col(k).dot(targets.col(k))) / (aligned.col(k).norm() * targets.col(k).norm());
}

}  // namespace

bool FactorizeOptions::IsValid(std::string* why) const {
  auto fail = [&](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (max_iterations < 1) return fail("max_iterations = " + std::to_string(max_iterations) + ": must be >= 1");
  if (!(step_tolerance > 0)) return fail("step_tolerance = " + Num(step_tolerance) + ": must be > 0");
  if (!(residual_tolerance > 0)) return fail("residual_tolerance = " + Num(residual_tolerance) + ": must be > 0");
  if (!(rank_tolerance > 0 && rank_tolerance < 1)) return fail("rank_tolerance = " + Num(rank_tolerance) + ": must be in (0, 1)");
  if (dense_limit < 0) return fail("dense_limit = " + std::to_string(dense_limit) + ": must be >= 0");
  return true;
}

FactorizeReport Factorize(const DualDomainProblem& p, const FactorizeOptions& o, const JobContext* ctx) {
  CheckProblem(p);
  const int n = p.structure.n;
  FactorizeReport r;
  r.structure_linearised = p.structure.linearised;
  r.unknowns_total = 2 * n * n + 2 * n;
  r.free_entries = static_cast<int>(p.structure.free.size());
  r.equalities = static_cast<int>(p.structure.equality.rows());
  r.linear_solver_given = ToString(o.linear_solver);
  const Eigen::MatrixXcd targets = Targets(p);
  DualDomainSystem sys(p.structure, p.magnitudes == Magnitudes::kFree);
  Eigen::VectorXd y = InitialY(sys, p, targets, InitialA(p, targets));

  const auto t0 = Clock::now();
  const bool sparse = o.linear_solver == LinearSolver::kSparseLu || o.linear_solver == LinearSolver::kSparseQr ||
                      (o.linear_solver == LinearSolver::kAuto && sys.columns() > o.dense_limit);
  const std::vector<Candidate> order = FillOrder(sys, targets);
  Selection sel(&sys, order, &r);
  sel.Fill(y, o.rank_tolerance, o.fill);
  if (ctx != nullptr) ctx->Progress(0.3, "rank check");
  const bool full = sel.Augment(y, o.rank_tolerance, o.rank_tolerance);
  r.direct = sys.direct_count();
  r.solved_unknowns = sys.columns();
  r.equations = sys.equations();
  r.seconds_selection = Seconds(t0);
  r.linear_solver_used = r.linear_solver_given;

  const auto t1 = Clock::now();
  if (!full && !o.levenberg_marquardt) {
    r.status = SolveStatus::kSingular;
    r.message = "the Jacobian stays rank deficient (rank " + std::to_string(r.jacobian_rank) + " of " +
                std::to_string(r.jacobian_cols) + ") after assigning every target eigenvector element";
  } else {
    // A start whose Jacobian SPQR finds rank deficient (an ill-conditioned start far from the
    // root) still tries Newton (the LU may be regular to round-off) and falls back to
    // Levenberg-Marquardt where it is not; the rank is checked again at the solution.
    LinearSolver method = o.linear_solver;
    if (method == LinearSolver::kAuto) method = sparse ? LinearSolver::kSparseLu : LinearSolver::kDenseQr;
    if (ctx != nullptr) ctx->Progress(0.4, "newton");
    Newton(sys, o, method, ctx, &y, &r);
    if (!full) {
      const RankInfo at_root = SparseQrRank(sys.Jacobian(y), o.rank_tolerance);
      r.jacobian_rank_at_solution = static_cast<int>(at_root.rank);
      r.message += "; the start's Jacobian was rank deficient (rank " + std::to_string(r.jacobian_rank) + " of " +
                   std::to_string(r.jacobian_cols) + "), at the returned point its rank is " +
                   std::to_string(at_root.rank);
    }
  }
  r.seconds_newton = Seconds(t1);
  r.residual = MaxAbs(sys.Residual(y));
  r.a = sys.A(y);
  r.eigenvectors.resize(n, n / 2);
  r.gamma.resize(n / 2);
  for (int k = 0; k < n / 2; ++k) {
    for (int i = 0; i < n; ++i) r.eigenvectors(i, k) = cd(y(sys.XRe(k, i)), y(sys.XIm(k, i)));
    r.gamma(k) = y(sys.Gamma(k));
  }
  if (r.a.allFinite()) Verify(p, targets, &r);
  return r;
}

}  // namespace modeshaper::assign
