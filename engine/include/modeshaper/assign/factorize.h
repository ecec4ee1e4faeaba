#pragma once
// Dual-Domain Eigenstate Factorization (thesis ch. V, eq. 56-85): given the structure of A~
// (fixed entries, free entries, linear equalities), all eigenvalues and rank-ordered target
// eigenvectors, find A~ and the eigenvectors by Newton's method on h(y) = 0 over
// y = [lambda_re, lambda_im, x_re, x_im, gamma, rows of A~] (2N^2 + 2N unknowns, eq. 68).
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Sparse>

#include "modeshaper/status.h"

namespace modeshaper {
class JobContext;
}
namespace modeshaper::models {
class PlantModel;
}

namespace modeshaper::assign {

// eq. 57 / 72 with linear g: A~(i, j) = values(i, j) for every entry not in `free`, and
// equality * a_free = rhs over the free entries (in the order of `free`).
struct AffineStructure {
  int n = 0;
  Eigen::MatrixXd values;             // fixed entries' values; free entries hold a start value
  std::vector<int> free;              // row-major entry indices i * n + j, ascending
  Eigen::MatrixXd equality;           // E x F, independent rows
  Eigen::VectorXd rhs;                // E
  std::vector<std::string> labels;    // JSON pointer (or description) of each equality row
  std::vector<std::string> redundant; // equalities dropped because others imply them
  bool linearised = false;            // physical couplings are nonlinear: equalities hold locally
};

// Structure of a plant model's A~ at parameters p: free entries are those some parameter
// moves; equalities are the linear dependencies among their derivatives (left null space of
// d vec(A~)/dp), plus the model's own equalities. Throws JobError(kInconsistentConstraints)
// naming `path` + the equality when the equalities contradict each other.
AffineStructure StructureFromModel(const models::PlantModel& model, const Eigen::VectorXd& p,
                                   const std::string& path);

enum class Magnitudes { kUnit, kGiven, kFree };
enum class LinearSolver { kAuto, kDenseQr, kSparseLu, kSparseQr };
// How Figure 23's fill picks eigenvector elements. kRankAware skips an element the equations
// and the earlier elements already fix (it would make the Jacobian singular); kLiteral takes
// the first |y~| - |h~| elements as the pseudo-code does and leaves any rank deficiency to the
// SPQR check and augmentation of section III.3.
enum class Fill { kRankAware, kLiteral };
std::string ToString(LinearSolver s);

struct DualDomainProblem {
  AffineStructure structure;
  Eigen::VectorXcd eigenvalues;       // N/2, one per conjugate pair (Im != 0)
  Eigen::MatrixXcd eigenvectors;      // N x H targets (H <= N/2), columns in rank order
  Magnitudes magnitudes = Magnitudes::kUnit;
  Eigen::VectorXd gamma;              // kGiven: N/2 magnitudes
  Eigen::MatrixXd initial_a;          // optional N x N start; empty = projection of X L X^-1
};

// Named defaults in one place.
struct FactorizeOptions {
  LinearSolver linear_solver = LinearSolver::kAuto;
  Fill fill = Fill::kRankAware;
  int max_iterations = 100;
  double step_tolerance = 1e-6;       // thesis: parameter change < 1e-6 between iterations
  double residual_tolerance = 1e-9;   // on max |h_i| at the end
  double rank_tolerance = 1e-10;      // relative to the largest column norm (SPQR tol)
  bool line_search = true;            // Armijo backtracking on ||h||^2 / 2
  // Levenberg-Marquardt where the Newton step is missing (singular J), the line search stalls,
  // or the start's Jacobian is rank deficient; false: those end as singular / diverged.
  bool levenberg_marquardt = true;
  int dense_limit = 600;              // kAuto: dense QR up to this many unknowns
  bool IsValid(std::string* why) const;
};

struct EigenvectorElement {
  int mode = 0;        // 0-based eigenvector (column of X)
  int state = 0;       // 0-based state (row)
  bool imag = false;   // x_imag (true) or x_real (false)
  double value = 0;
};

struct NewtonIterate {
  int iteration = 0;
  double residual = 0;  // max |h| before the step
  double step = 0;      // max |alpha * delta|
  double alpha = 0;     // Newton: line-search step length; Levenberg-Marquardt: 1
  bool levenberg_marquardt = false;  // the step was a Levenberg-Marquardt step
  double mu = 0;        // LM: damping after the step's gain-ratio update
};

struct FactorizeReport {
  SolveStatus status = SolveStatus::kNotSet;
  std::string message;
  Eigen::MatrixXd a;                  // N x N
  Eigen::MatrixXcd eigenvectors;      // N x N/2 solution
  Eigen::VectorXd gamma;              // N/2
  // Bookkeeping of eq. 68-82.
  int unknowns_total = 0;             // 2N^2 + 2N
  int direct = 0;                     // b_direct ones
  int solved_unknowns = 0;            // |y~|
  int equations = 0;                  // |h~|
  int free_entries = 0, equalities = 0;
  std::vector<EigenvectorElement> assigned;     // Figure 23 fill, in order
  std::vector<EigenvectorElement> implied;      // skipped: fixed by the equations + earlier ones
  std::vector<EigenvectorElement> augmented;    // added after the SPQR rank check
  bool fill_pivoted = false;  // Figure 23's order left the fill ill-conditioned; threshold pivoting used
  int jacobian_rank = 0, jacobian_cols = 0;
  double rank_tolerance_used = 0;
  std::string linear_solver_given, linear_solver_used;
  std::vector<NewtonIterate> iterations;
  // Globalisation: accepted steps of each kind, rejected LM trials (mu raised), hand-overs
  // from Newton to LM (a singular J, a stalled line search, or a rank-deficient start).
  int newton_steps = 0, lm_steps = 0, lm_rejected = 0, switches_to_lm = 0;
  int jacobian_rank_at_solution = -1;  // SPQR rank at the returned point when the start's was deficient
  double residual = 0;                // max |h~| at the returned point
  // Independent check with Eigen's eigensolver on the returned A~.
  Eigen::VectorXcd computed_eigenvalues;  // matched to [lambda, conj(lambda)]
  double eigenvalue_error = 0;            // max |lambda_c - lambda| / max(1, |lambda|)
  double assigned_element_error = 0;      // max |x_c(i) - target(i)| over assigned elements
  Eigen::VectorXd target_match;           // per mode |<x_c, target>| / (|x_c| |target|)
  bool structure_linearised = false;
  double seconds_selection = 0, seconds_newton = 0;
};

// Throws JobError (paths under /spec) for odd N, a wrong eigenvalue count, repeated or real
// eigenvalues, zero or non-finite eigenvectors, bad magnitudes, or a structure with fewer free
// directions than the N eigenvalue conditions. Cheap: no numerics beyond comparisons.
void CheckProblem(const DualDomainProblem& problem);

// Never throws for numerical outcomes (see report.status); throws JobError for invalid input
// (odd N, repeated eigenvalues, zero eigenvectors, a structure too rigid for N eigenvalues).
FactorizeReport Factorize(const DualDomainProblem& problem, const FactorizeOptions& options,
                          const JobContext* ctx = nullptr);

}  // namespace modeshaper::assign
