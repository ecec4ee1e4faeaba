#pragma once
// The optimisation variant as a C++ function other modules call (e.g. a Pareto sweep over phi
// with warm starts): one solve from a given start, a seeded Monte Carlo study, and the
// eigen-match diagnostics of a design (Figure 30).
#include <optional>
#include <vector>

#include "modeshaper/optimize/backend.h"
#include "modeshaper/optimize/problem.h"

namespace modeshaper::optimize {

// What a design achieves, judged on A~(p) itself whatever the formulation.
struct DesignFigures {
  double j_comp = 0;             // eq. 29, Frobenius, specified eigenstates only
  double j_norm = 0;             // the same residual in the problem's norm
  double max_unspecified_real = 0;  // J2 of appendix F: max Re over the unspecified eigenvalues
  bool phi_met = false;
};

struct EigenMatchDiagnostics {
  Eigen::VectorXcd target_eigenvalues, achieved_eigenvalues;  // paired (MatchEigenvalues)
  Eigen::VectorXcd unspecified_eigenvalues;                   // the rest, by descending Re
  // Per target k and state i: phase of x_i/x_ref minus that of the target, wrapped to
  // (-pi, pi], and |x_i/x_ref| / |t_i/t_ref| - 1 (Figure 30B). Rows: targets, cols: states.
  Eigen::MatrixXd phase_error, amplitude_error;
  Eigen::MatrixXcd achieved_eigenvectors;                     // scaled so x_ref = t_ref
  int reference_state = 0;                                    // 0-based
};

struct TrialResult {
  SolverResult solve;
  Eigen::VectorXd parameters;    // full model parameter vector
  DesignFigures figures;
  SolveStatus status = SolveStatus::kNotSet;  // solve status, kPhiNotMet when it converged above phi
};

// One solve. `start` is a full model parameter vector (a warm start, or a random draw); for
// the relaxed formulation the free eigenstates start from A~(start)'s own.
TrialResult Optimize(const OptimizeProblem& problem, const Backend& backend,
                     const SolverOptions& options, const Eigen::VectorXd& start,
                     const JobContext& ctx);

DesignFigures Figures(const OptimizeProblem& problem, const Eigen::VectorXd& parameters);
EigenMatchDiagnostics Diagnose(const OptimizeProblem& problem, const Eigen::VectorXd& parameters,
                               int reference_state = 0);

struct StudyOptions {
  int random_trials = 0;                 // starts uniform in each variable's start range
  std::vector<Eigen::VectorXd> starts;   // explicit full parameter vectors, run first
  std::uint64_t seed = 1;
  int threads = 1;
  double best_fraction = 0.01;           // "within 1 % of the best J"
};

struct StudySummary {
  int trials = 0;
  double j_min = 0, j_q1 = 0, j_median = 0, j_q3 = 0, j_max = 0;  // over all trials
  double phi_met_fraction = 0;
  double within_best_fraction = 0;       // among phi-met trials, J_comp <= (1 + f) * best
  // Every trial, phi met or not, with J_comp <= (1 + f) * the least J_comp of all: how many
  // starts reach the best J (the relaxed formulation's cost does not see phi on A~).
  double within_best_j_fraction = 0;
  int best_trial = -1;                   // least J_comp among phi-met trials, else least J_comp
  long long evaluations = 0;
  double seconds = 0;                    // wall time of the study
};

struct StudyResult {
  std::vector<TrialResult> trials;
  StudySummary summary;
};

// Draws start k from a generator seeded by (seed, k), so results do not depend on threads.
Eigen::VectorXd RandomStart(const OptimizeProblem& problem, std::uint64_t seed, int trial);
StudyResult MonteCarlo(const OptimizeProblem& problem, const Backend& backend,
                       const SolverOptions& options, const StudyOptions& study,
                       const JobContext& ctx);

}  // namespace modeshaper::optimize
