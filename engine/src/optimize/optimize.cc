// One solve from a start, the figures a design achieves, and the Figure 30 diagnostics.
#include "modeshaper/optimize/optimize.h"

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

// Projected Levenberg-Marquardt on f = |r|^2 / 2 with the Nlp's Gauss-Newton Hessian H and
// gradient g: (H_FF + mu (diag H_FF + eps)) d_F = -g_F over the variables F not held at a bound
// by the gradient, the trial point clamped to the box; accepted when f falls and the violation
// (bounds, linear and eigenvalue constraints) does not rise.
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
  const double h0 = Violation(nlp, x, p.c);
  const int n = nlp.variables();
  const bool objective_first = design_nlp != nullptr && design_nlp->problem().formulation == Formulation::kStrict;
  double mu = 1e-4;
  for (int step = 0; step < 4 * max_steps && r->polish_steps < max_steps; ++step) {
    if (!(p.f > kRoundOffF) || ctx.ShouldStop()) break;  // J ~ 1e-13: round-off
    std::vector<int> free;
    for (int i = 0; i < n; ++i) {
      const bool at_lower = x(i) <= nlp.lower()(i) && p.grad(i) > 0;
      const bool at_upper = x(i) >= nlp.upper()(i) && p.grad(i) < 0;
      if (!at_lower && !at_upper) free.push_back(i);
    }
    if (free.empty()) break;
    const auto nf = static_cast<Eigen::Index>(free.size());
    Eigen::MatrixXd h(nf, nf);
    Eigen::VectorXd g(nf);
    for (Eigen::Index a = 0; a < nf; ++a) {
      g(a) = p.grad(free[static_cast<std::size_t>(a)]);
      for (Eigen::Index b = 0; b < nf; ++b) h(a, b) = p.hessian(free[static_cast<std::size_t>(a)], free[static_cast<std::size_t>(b)]);
    }
    const double scale = std::max(h.diagonal().maxCoeff(), 1e-300);
    Eigen::MatrixXd lhs = h;
    lhs.diagonal() += mu * (h.diagonal() + Eigen::VectorXd::Constant(nf, 1e-12 * scale));
    const Eigen::VectorXd d = lhs.ldlt().solve(-g);
    Eigen::VectorXd xt = x;
    for (Eigen::Index a = 0; a < nf; ++a) xt(free[static_cast<std::size_t>(a)]) += d(a);
    xt = xt.cwiseMax(nlp.lower()).cwiseMin(nlp.upper());
    NlpPoint q;
    ++r->evaluations;
    // Strict: f first (the residual alone), so a step that does not lower f is rejected without
    // the eigen-decomposition, with the same outcome as a full evaluation's. (The relaxed
    // formulation's objective is its whole evaluation.)
    double ft = 0;
    const bool ok = d.allFinite() && (!objective_first || (nlp.EvaluateObjective(xt, &ft) && ft < p.f)) &&
                    nlp.Evaluate(xt, false, &q);
    if (ok && q.f < p.f && Violation(nlp, xt, q.c) <= h0) {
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

TrialResult Solve(const DesignNlp& nlp, const Backend& backend, const SolverOptions& options,
                  const Eigen::VectorXd& start, const JobContext& ctx) {
  TrialResult t;
  if (options.ipopt.mu_oracle == IpoptOptions::MuOracle::kAuto) {
    SolverOptions resolved = options;
    resolved.ipopt.mu_oracle = nlp.problem().formulation == Formulation::kStrict ? IpoptOptions::MuOracle::kProbing
                                                                                 : IpoptOptions::MuOracle::kQualityFunction;
    backend.Solve(nlp, nlp.FromParameters(start), resolved, ctx, &t.solve);
  } else {
    backend.Solve(nlp, nlp.FromParameters(start), options, ctx, &t.solve);
  }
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
