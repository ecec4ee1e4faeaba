// One solve from a start, the figures a design achieves, and the Figure 30 diagnostics.
#include "modeshaper/optimize/optimize.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "optimize/formulation.h"
#include "optimize/residual.h"
#include "optimize/study.h"

namespace modeshaper::optimize {

DesignFigures Figures(const OptimizeProblem& problem, const Eigen::VectorXd& parameters) {
  const internal::TargetMatrices t = internal::Targets(problem);
  const Eigen::MatrixXd a = problem.model->ClosedLoop(parameters);
  DesignFigures f;
  const Eigen::MatrixXcd r = internal::Residual(a, t.x, t.lambda);
  f.j_comp = internal::MatrixNorm(r, Norm::kFrobenius);  // eq. 29
  f.j_norm = internal::MatrixNorm(r, problem.norm);
  f.max_unspecified_real = -std::numeric_limits<double>::infinity();
  if (!a.allFinite()) {
    f.j_comp = f.j_norm = f.max_unspecified_real = std::numeric_limits<double>::infinity();
    return f;
  }
  internal::EigenvalueSolver es;
  if (!es.Compute(a)) {
    f.max_unspecified_real = std::numeric_limits<double>::infinity();
    f.phi_met = false;
    return f;
  }
  const internal::EigenSplit split = internal::SplitEigenvalues(t.lambda, es.values());
  if (!split.unspecified.empty()) f.max_unspecified_real = es.values()(split.unspecified.front()).real();
  f.phi_met = f.max_unspecified_real <= problem.phi + problem.phi_tolerance;
  return f;
}

EigenMatchDiagnostics Diagnose(const OptimizeProblem& problem, const Eigen::VectorXd& parameters, int reference_state) {
  const internal::TargetMatrices t = internal::Targets(problem);
  const Eigen::MatrixXd a = problem.model->ClosedLoop(parameters);
  Eigen::EigenSolver<Eigen::MatrixXd> es(a);
  const internal::EigenSplit split = internal::SplitEigenvalues(t.lambda, es.eigenvalues());
  const auto m = t.lambda.size();
  const auto n = a.rows();
  EigenMatchDiagnostics d;
  d.reference_state = reference_state;
  d.target_eigenvalues = t.lambda;
  d.achieved_eigenvalues.resize(m);
  d.achieved_eigenvectors.resize(n, m);
  d.phase_error.resize(m, n);
  d.amplitude_error.resize(m, n);
  for (Eigen::Index k = 0; k < m; ++k) {
    const int i = split.specified[static_cast<std::size_t>(k)];
    d.achieved_eigenvalues(k) = es.eigenvalues()(i);
    Eigen::VectorXcd v = es.eigenvectors().col(i);
    const std::complex<double> tr = t.x(reference_state, k), vr = v(reference_state);
    if (std::abs(vr) > 0) v *= tr / vr;  // the eigenvector's scale is arbitrary: match x_ref
    d.achieved_eigenvectors.col(k) = v;
    for (Eigen::Index s = 0; s < n; ++s) {
      const std::complex<double> want = t.x(s, k) / tr, got = v(s) / tr;
      if (std::abs(want) > 0) {
        d.phase_error(k, s) = std::arg(got / want);  // wrapped to (-pi, pi]
        d.amplitude_error(k, s) = std::abs(got) / std::abs(want) - 1.0;
      } else {
        d.phase_error(k, s) = 0;
        d.amplitude_error(k, s) = std::abs(got);  // a zero target element: the absolute amplitude
      }
    }
  }
  d.unspecified_eigenvalues.resize(static_cast<Eigen::Index>(split.unspecified.size()));
  for (std::size_t k = 0; k < split.unspecified.size(); ++k)
    d.unspecified_eigenvalues(static_cast<Eigen::Index>(k)) = es.eigenvalues()(split.unspecified[k]);
  return d;
}

namespace internal {

namespace {
// f = J^2/2 at or below this is round-off (J <= 1.4e-13): the polish stops there, and a design
// that feasible is a global minimum of J, whatever stopped the backend.
constexpr double kRoundOffF = 1e-26;
// The polish stops after an accepted step that lowered f by at most this fraction of f (J by
// at most half that, ~1e-13 relative: its last few digits). Where the eigenvalue constraint is
// active (strict tight), the steps after it only moved J in the 16th digit while the rejected
// ones that followed, until mu exceeded 1e6, took ~10 of a trial's ~65 evaluations.
constexpr double kPolishMinDecrease = 1e-12;
// The polish accepts a step whose violation exceeds its start's by at most this (and at most
// (phi_tolerance / 10)^2).
constexpr double kPolishViolationSlack = 1e-14;
// Second-order corrections per polish step.
constexpr int kCorrections = 6;

// The polish step: min q(d) = d'B d / 2 + g'd over the box lo <= d <= hi and the linearised
// constraints G d <= e (each with e >= 0, so d = 0 is feasible), by a primal active-set method:
// from d = 0, equality-constrained steps on a working set of rows and bound-fixed variables,
// a ratio test that adds the first blocking row or bound, and the most negative multiplier
// dropped at each working-set optimum. B is positive definite, so q has one minimiser there.
// A solve that gives a non-finite step ends it with the step so far in *d.
void ActiveSetStep(const Eigen::MatrixXd& b, const Eigen::VectorXd& g, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
                   const Eigen::MatrixXd& gm, const Eigen::VectorXd& e, std::vector<signed char>* fixed, Eigen::VectorXd* d,
                   std::vector<Eigen::Index>* working) {
  const Eigen::Index n = g.size(), m = gm.rows();
  d->setZero(n);
  std::vector<Eigen::Index>& work = *working;  // rows held at G_i d = e_i
  work.clear();
  std::vector<bool> in_work(static_cast<std::size_t>(m), false);
  // A row active at d = 0 joins when it is independent of those already in (a complex pair's
  // two real parts give the same row twice).
  auto independent = [&](Eigen::Index row) {
    std::vector<Eigen::Index> rows(work);
    rows.push_back(row);
    Eigen::MatrixXd a = gm(rows, Eigen::all);
    for (Eigen::Index i = 0; i < n; ++i)
      if ((*fixed)[static_cast<std::size_t>(i)] != 0) a.col(i).setZero();
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a.transpose());
    qr.setThreshold(1e-10);
    return qr.rank() == a.rows();
  };
  for (Eigen::Index r = 0; r < m; ++r)
    if (e(r) <= 0 && independent(r)) {
      work.push_back(r);
      in_work[static_cast<std::size_t>(r)] = true;
    }
  const double gscale = std::max(1.0, g.lpNorm<Eigen::Infinity>());
  const int limit = static_cast<int>(3 * (n + m)) + 10;
  for (int it = 0; it < limit; ++it) {
    std::vector<Eigen::Index> free;
    for (Eigen::Index i = 0; i < n; ++i)
      if ((*fixed)[static_cast<std::size_t>(i)] == 0) free.push_back(i);
    const auto nf = static_cast<Eigen::Index>(free.size());
    const auto nw = static_cast<Eigen::Index>(work.size());
    const Eigen::VectorXd grad = b * *d + g;
    // Range-space solve of the working set's KKT system: B_FF p = -grad_F - G_W' nu, G_W p = 0.
    // (B is LM-damped but can be ill-conditioned where the residual leaves directions free, as
    // at an exact design; LDL' of B keeps the plain LM step there.)
    const Eigen::MatrixXd gw = gm(work, free);
    Eigen::VectorXd p_f = Eigen::VectorXd::Zero(nf), nu = Eigen::VectorXd::Zero(nw);
    if (nf > 0) {
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(b(free, free));
      p_f = ldlt.solve(-grad(free));
      if (nw > 0) {
        const Eigen::MatrixXd bg = ldlt.solve(gw.transpose());  // B^-1 G_W'
        nu = (gw * bg).completeOrthogonalDecomposition().solve(gw * p_f);
        p_f -= bg * nu;
      }
      if (!p_f.allFinite() || !nu.allFinite()) return;
    }
    Eigen::VectorXd p = Eigen::VectorXd::Zero(n);
    p(free) = p_f;
    // Ratio test: the largest alpha <= 1 keeping every bound and row outside the working set.
    double alpha = 1;
    Eigen::Index block_var = -1, block_row = -1;
    for (Eigen::Index i : free) {
      if (p(i) > 0 && (*d)(i) + p(i) > hi(i)) {
        const double t = std::max(0.0, (hi(i) - (*d)(i)) / p(i));
        if (t < alpha) alpha = t, block_var = i, block_row = -1;
      } else if (p(i) < 0 && (*d)(i) + p(i) < lo(i)) {
        const double t = std::max(0.0, (lo(i) - (*d)(i)) / p(i));
        if (t < alpha) alpha = t, block_var = i, block_row = -1;
      }
    }
    const Eigen::VectorXd gp = gm * p, gd = gm * *d;
    for (Eigen::Index r = 0; r < m; ++r) {
      if (in_work[static_cast<std::size_t>(r)] || !(gp(r) > 0) || gd(r) + gp(r) <= e(r)) continue;
      const double t = std::max(0.0, (e(r) - gd(r)) / gp(r));
      if (t < alpha) alpha = t, block_row = r, block_var = -1;
    }
    *d += alpha * p;
    if (block_var >= 0) {
      (*d)(block_var) = p(block_var) > 0 ? hi(block_var) : lo(block_var);
      (*fixed)[static_cast<std::size_t>(block_var)] = p(block_var) > 0 ? 1 : -1;
      continue;
    }
    if (block_row >= 0) {
      work.push_back(block_row);
      in_work[static_cast<std::size_t>(block_row)] = true;
      continue;
    }
    // d is the working set's minimiser: drop the most negative multiplier, or stop.
    const Eigen::VectorXd full = b * *d + g;
    double worst = -1e-10 * gscale;
    Eigen::Index drop_row = -1, drop_var = -1;
    for (Eigen::Index w = 0; w < nw; ++w)
      if (nu(w) < worst) worst = nu(w), drop_row = w, drop_var = -1;
    const Eigen::VectorXd lagrangian = full + gm(work, Eigen::all).transpose() * nu;
    for (Eigen::Index i = 0; i < n; ++i) {
      const signed char s = (*fixed)[static_cast<std::size_t>(i)];
      if (s == 0) continue;
      const double multiplier = s > 0 ? -lagrangian(i) : lagrangian(i);  // >= 0 where the bound holds d back
      if (multiplier < worst) worst = multiplier, drop_var = i, drop_row = -1;
    }
    if (drop_row >= 0) {
      in_work[static_cast<std::size_t>(work[static_cast<std::size_t>(drop_row)])] = false;
      work.erase(work.begin() + drop_row);
    } else if (drop_var >= 0) {
      (*fixed)[static_cast<std::size_t>(drop_var)] = 0;
    } else {
      return;
    }
  }
}

}  // namespace

SolveStatus TrialStatus(const SolverResult& solve, const DesignFigures& figures, double feasibility_tolerance) {
  SolveStatus s = solve.status;
  const bool feasible = std::sqrt(solve.violation) <= feasibility_tolerance;
  const bool stopped_short = s == SolveStatus::kIterationLimit || s == SolveStatus::kInfeasible ||
                             s == SolveStatus::kDiverged || s == SolveStatus::kSingular;
  if (stopped_short && feasible && solve.f <= kRoundOffF) s = SolveStatus::kConverged;
  if (s == SolveStatus::kInfeasible && feasible) s = SolveStatus::kIterationLimit;
  if (s == SolveStatus::kConverged && !figures.phi_met) s = SolveStatus::kPhiNotMet;
  return s;
}

namespace {

// The Nlp's finite constraint bounds as rows "G d <= e" of the polish step: an upper bound as
// +row, a lower bound as -row.
struct ConstraintRows {
  std::vector<Eigen::Index> index;  // into c
  std::vector<double> sign;
  // How far row k's constraint lies beyond its bound at c (> 0: violated).
  double Beyond(const Nlp& nlp, std::size_t k, const Eigen::VectorXd& c) const {
    const Eigen::Index i = index[k];
    return sign[k] > 0 ? c(i) - nlp.constraint_upper()(i) : nlp.constraint_lower()(i) - c(i);
  }
};

ConstraintRows FiniteRows(const Nlp& nlp) {
  ConstraintRows rows;
  for (Eigen::Index i = 0; i < nlp.constraints(); ++i) {
    if (std::isfinite(nlp.constraint_upper()(i))) rows.index.push_back(i), rows.sign.push_back(1);
    if (std::isfinite(nlp.constraint_lower()(i))) rows.index.push_back(i), rows.sign.push_back(-1);
  }
  return rows;
}

// Second-order correction of a polish step to xt (evaluated in *q) that lowered f but left the
// violation above h_allowed: a curved constraint that the step held to first order has moved off
// its level. Up to kCorrections least-change moves (B's metric over the free variables, the
// Jacobian gm at the step's origin p) back onto the working set's levels and out of any newly
// violated row. On success *xt and *q are the corrected point; it counts its evaluations.
void Correct(const Nlp& nlp, const ConstraintRows& rows, const Eigen::MatrixXd& gm, const Eigen::MatrixXd& b,
             const std::vector<signed char>& fixed, const std::vector<Eigen::Index>& working, const NlpPoint& p,
             double h_allowed, bool objective_first, Eigen::VectorXd* xt, NlpPoint* q, SolverResult* r) {
  std::vector<Eigen::Index> free;
  for (std::size_t i = 0; i < fixed.size(); ++i)
    if (fixed[i] == 0) free.push_back(static_cast<Eigen::Index>(i));
  if (free.empty()) return;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(b(free, free));
  Eigen::VectorXd xc = *xt;
  NlpPoint qc = *q;
  double h_last = Violation(nlp, *xt, q->c);
  for (int k = 0; k < kCorrections; ++k) {
    std::vector<Eigen::Index> soc(working);
    Eigen::VectorXd excess(gm.rows());
    for (std::size_t j = 0; j < rows.index.size(); ++j) {
      const auto row = static_cast<Eigen::Index>(j);
      excess(row) = rows.Beyond(nlp, j, qc.c) - std::max(0.0, rows.Beyond(nlp, j, p.c));
      if (excess(row) > 0 && std::find(soc.begin(), soc.end(), row) == soc.end()) soc.push_back(row);
    }
    if (soc.empty()) return;
    const Eigen::MatrixXd gf = gm(soc, free);
    const Eigen::MatrixXd bg = ldlt.solve(gf.transpose());  // B^-1 G'
    // (A complex pair's two real parts give one row twice: the minimum-norm solution.)
    const Eigen::VectorXd dc = bg * (gf * bg).completeOrthogonalDecomposition().solve(-excess(soc));
    if (!dc.allFinite()) return;
    xc(free) += dc;
    xc = xc.cwiseMax(nlp.lower()).cwiseMin(nlp.upper());
    ++r->evaluations;
    double fc = 0;
    if ((objective_first && !(nlp.EvaluateObjective(xc, &fc) && fc < p.f)) || !nlp.Evaluate(xc, false, &qc) || !(qc.f < p.f))
      return;
    const double hc = Violation(nlp, xc, qc.c);
    if (hc <= h_allowed) {
      *xt = xc;
      *q = std::move(qc);
      return;
    }
    if (!(hc < h_last)) return;
    h_last = hc;
  }
}

}  // namespace

// Levenberg-Marquardt on f = |r|^2 / 2 with the Nlp's Gauss-Newton Hessian H and gradient g,
// each step the minimiser of d'(H + mu (diag H + eps)) d / 2 + g'd within the box and the
// linearised constraints (ActiveSetStep): a constraint at or beyond its bound is held there to
// first order, so the polish can follow an active eigenvalue constraint instead of stopping at
// it; Correct then takes a curved constraint back to its level. A step is accepted when f falls
// and the violation (bounds, linear and eigenvalue constraints) stays within the start's, or
// within (phi_tolerance / 10)^2 (a curved constraint's second-order term: 1e-7 in Re lambda by
// default).
void Polish(const Nlp& nlp, int max_steps, const JobContext& ctx, SolverResult* r) {
  if (max_steps <= 0 || !nlp.gauss_newton() || r->x.size() != nlp.variables()) return;
  const auto start = std::chrono::steady_clock::now();
  const auto* design_nlp = dynamic_cast<const DesignNlp*>(&nlp);
  // A gradient backend's last derivative evaluation is usually at r->x: then it is reused.
  const bool reused = design_nlp != nullptr && design_nlp->HasDerivativePoint(r->x);
  NlpPoint p;
  if (!nlp.Evaluate(r->x, true, &p)) return;
  if (!reused) ++r->evaluations;
  Eigen::VectorXd x = r->x;
  const double slack = design_nlp != nullptr ? std::pow(0.1 * design_nlp->problem().phi_tolerance, 2) : 0.0;
  const double h_allowed = std::max(Violation(nlp, x, p.c), std::min(slack, kPolishViolationSlack));
  const int n = nlp.variables();
  const bool objective_first = design_nlp != nullptr && design_nlp->problem().formulation == Formulation::kStrict;
  const Eigen::VectorXd &lower = nlp.lower(), &upper = nlp.upper();
  const ConstraintRows rows = FiniteRows(nlp);
  const auto m = static_cast<Eigen::Index>(rows.index.size());
  double mu = 1e-4;
  for (int step = 0; step < 4 * max_steps && r->polish_steps < max_steps; ++step) {
    if (!(p.f > kRoundOffF) || ctx.ShouldStop()) break;  // J ~ 1e-13: round-off
    // The constraints' linearisations G d <= e at x, e >= 0: a violated one may not get worse.
    Eigen::MatrixXd gm(m, n);
    Eigen::VectorXd e(m);
    for (std::size_t k = 0; k < rows.index.size(); ++k) {
      const auto row = static_cast<Eigen::Index>(k);
      gm.row(row) = rows.sign[k] * p.jac.row(rows.index[k]);
      e(row) = std::max(0.0, -rows.Beyond(nlp, k, p.c));
    }
    const Eigen::VectorXd lo = (lower - x).cwiseMin(0.0), hi = (upper - x).cwiseMax(0.0);
    std::vector<signed char> fixed(static_cast<std::size_t>(n), 0);
    for (int i = 0; i < n; ++i) {
      if (lo(i) >= 0 && p.grad(i) > 0) fixed[static_cast<std::size_t>(i)] = -1;
      if (hi(i) <= 0 && p.grad(i) < 0) fixed[static_cast<std::size_t>(i)] = 1;
    }
    const double scale = std::max(p.hessian.diagonal().maxCoeff(), 1e-300);
    Eigen::MatrixXd b = p.hessian;
    b.diagonal() += mu * (p.hessian.diagonal() + Eigen::VectorXd::Constant(n, 1e-12 * scale));
    Eigen::VectorXd d;
    std::vector<Eigen::Index> working;
    ActiveSetStep(b, p.grad, lo, hi, gm, e, &fixed, &d, &working);
    Eigen::VectorXd xt = (x + d).cwiseMax(lower).cwiseMin(upper);
    NlpPoint q;
    ++r->evaluations;
    // Strict: f first (the residual alone), so a step that does not lower f is rejected without
    // the eigen-decomposition, with the same outcome as a full evaluation's. (The relaxed
    // formulation's objective is its whole evaluation.)
    double ft = 0;
    const bool ok = d.allFinite() && d.squaredNorm() > 0 &&
                    (!objective_first || (nlp.EvaluateObjective(xt, &ft) && ft < p.f)) && nlp.Evaluate(xt, false, &q) &&
                    q.f < p.f;
    if (ok && m > 0 && Violation(nlp, xt, q.c) > h_allowed)
      Correct(nlp, rows, gm, b, fixed, working, p, h_allowed, objective_first, &xt, &q, r);
    if (ok && Violation(nlp, xt, q.c) <= h_allowed) {
      NlpPoint qd;
      ++r->evaluations;
      if (!nlp.Evaluate(xt, true, &qd)) break;
      const bool round_off = p.f - q.f <= kPolishMinDecrease * p.f;
      x = xt;
      p = std::move(qd);
      ++r->polish_steps;
      mu = std::max(mu * 0.1, 1e-12);
      if (round_off) break;  // f no longer falls by more than round-off: the next steps would not move J
    } else {
      mu *= 10;
      if (mu > 1e6) break;
    }
  }
  if (r->polish_steps > 0) {
    r->x = x;
    r->f = p.f;
    r->violation = Violation(nlp, x, p.c);
  }
  r->seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

SolverOptions ResolvedOptions(const DesignNlp& nlp, const SolverOptions& options) {
  SolverOptions resolved = options;
  if (options.ipopt.mu_oracle == IpoptOptions::MuOracle::kAuto)
    resolved.ipopt.mu_oracle = nlp.problem().formulation == Formulation::kStrict ? IpoptOptions::MuOracle::kProbing
                                                                                 : IpoptOptions::MuOracle::kQualityFunction;
  // Pattern search hands over to the polish when one follows (PatternSearchOptions, stops).
  const bool polished = options.polish_iterations > 0 && nlp.gauss_newton();
  PatternSearchOptions& ps = resolved.pattern;
  ps.mesh_tolerance = ps.MeshTolerance(polished);
  ps.stall_iterations = ps.StallIterations(polished);
  ps.stall_tolerance = ps.StallTolerance(polished);
  return resolved;
}

TrialResult Solve(const DesignNlp& nlp, const Backend& backend, const SolverOptions& options,
                  const Eigen::VectorXd& start, const JobContext& ctx) {
  TrialResult t;
  backend.Solve(nlp, nlp.FromParameters(start), ResolvedOptions(nlp, options), ctx, &t.solve);
  if (t.solve.status != SolveStatus::kCancelled) Polish(nlp, options.polish_iterations, ctx, &t.solve);
  t.parameters = nlp.ToParameters(t.solve.x);
  t.figures = Figures(nlp.problem(), t.parameters);
  t.status = TrialStatus(t.solve, t.figures, nlp.problem().phi_tolerance);
  return t;
}

}  // namespace internal

TrialResult Optimize(const OptimizeProblem& problem, const Backend& backend, const SolverOptions& options,
                     const Eigen::VectorXd& start, const JobContext& ctx) {
  CheckProblem(problem, "/spec");
  if (start.size() != problem.model->parameter_count()) {
    throw JobError(ErrorCode::kInvalidSpec, "/spec/starts",
                   "a start has " + std::to_string(start.size()) + " parameters, the model has " +
                       std::to_string(problem.model->parameter_count()));
  }
  const internal::DesignNlp nlp(problem, "/spec");
  return internal::Solve(nlp, backend, options, start, ctx);
}

}  // namespace modeshaper::optimize
