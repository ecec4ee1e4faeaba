#pragma once
#include "modeshaper/optimize/optimize.h"
#include "optimize/formulation.h"

namespace modeshaper::optimize::internal {

// A solve on a prepared Nlp (Monte Carlo shares one between its trials).
TrialResult Solve(const DesignNlp& nlp, const Backend& backend, const SolverOptions& options,
                  const Eigen::VectorXd& start, const JobContext& ctx);

// The options a trial's backend gets: Ipopt's kAuto mu oracle by formulation, and pattern
// search's unset stops, the hand-over ones when the polish follows (polish_iterations > 0 on a
// Gauss-Newton Nlp), else the final ones.
SolverOptions ResolvedOptions(const DesignNlp& nlp, const SolverOptions& options);

// Levenberg-Marquardt polish of r->x on the Gauss-Newton Nlp within the box and the
// constraints' linearisations (at most max_steps accepted steps; stops at round-off J, or once
// a step lowers f by at most 1e-12 of it).
void Polish(const Nlp& nlp, int max_steps, const JobContext& ctx, SolverResult* r);

// The engine status of a trial, describing the design it returns (docs/kinds/optimize.md,
// "Statuses"): the backend's status, except that a backend that stopped short (iteration limit,
// infeasible, diverged, singular) on a design that is feasible (sqrt(violation) <= tolerance)
// with J at round-off (f <= 1e-26) is `converged`, a backend `infeasible` on a feasible design
// is `iteration_limit`, and `converged` with phi not met on A~ is `phi_not_met`. The raw
// status keeps the backend's word.
SolveStatus TrialStatus(const SolverResult& solve, const DesignFigures& figures, double feasibility_tolerance);

// The study's summary of its trials (StudySummary, without `seconds`): quartiles over all
// trials, the best trial (least J_comp among those meeting phi, else least J_comp), and the
// fractions within `best_fraction` of the best J — among phi-met trials against the best
// phi-met one, and over all trials against the least J (phi not asked).
StudySummary Summarize(const std::vector<TrialResult>& trials, double best_fraction);

// Linear-interpolation quantile (NumPy's default) of unsorted values.
double Quantile(std::vector<double> values, double q);

}  // namespace modeshaper::optimize::internal
