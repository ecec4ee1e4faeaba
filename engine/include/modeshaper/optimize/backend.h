#pragma once
// Solver backends for an Nlp (Drake-style): a backend declares what it supports; the public,
// non-virtual Solve checks capability, merges the job's limits into the options, resets the
// result and calls DoSolve. Results are generic, with typed per-backend details.
#include <memory>
#include <optional>
#include <string>
#include <variant>

#include "modeshaper/job.h"
#include "modeshaper/optimize/nlp.h"
#include "modeshaper/status.h"

namespace modeshaper::optimize {

enum class BackendKind { kIpopt, kPatternSearch, kCobyla };
std::string_view ToString(BackendKind k);

struct Capabilities {
  bool needs_derivatives = false;     // uses grad/jac: the Nlp must be smooth
  bool nonlinear_constraints = false; // handles c(x) directly
};

// Defaults are named here once; 0 for a limit means "the backend's default".
struct IpoptOptions {
  // The models give exact first derivatives only. kGaussNewton: when the Nlp is a squared
  // residual (Frobenius norm), the objective's Hessian is Re(Jr^H Jr) (exact at a zero
  // residual) and the constraints' curvature is taken as zero; otherwise, and with
  // kLimitedMemory, Ipopt's L-BFGS approximation.
  enum class Hessian { kGaussNewton, kLimitedMemory };
  Hessian hessian = Hessian::kGaussNewton;
  double tolerance = 1e-8;            // Ipopt `tol` (its default)
  double constraint_tolerance = 1e-8; // Ipopt `constr_viol_tol`
  int max_iterations = 500;           // Ipopt `max_iter`
  // Ours, on top of Ipopt's tests: stop ("stalled", converged) once the iterate is feasible
  // and f fell by less than stall_tolerance * |f| over stall_iterations iterations (0: off).
  int stall_iterations = 10;
  double stall_tolerance = 1e-6;
  // Crawl rule: stop ("crawling", iteration_limit) once crawl_count of the last crawl_window
  // regular iterations needed >= crawl_line_search_trials backtracks (step <= 2^-7 of Newton's);
  // the polish then takes the point (0 window: off).
  int crawl_window = 30;
  int crawl_count = 24;
  int crawl_line_search_trials = 8;
  // Ipopt `acceptable_tol` (its default 1e-6) and `acceptable_iter` (its default 15): Ipopt
  // hands over at the first iterate within 1e-2 of its scaled optimality error and feasible to
  // constraint_tolerance, and the polish (which follows an active constraint since 13 Dec 2026)
  // finishes the design. On the ch. VI rows, against the earlier 1e-4 held for 5 iterations,
  // Ipopt's iterations per trial fell 16.7 -> 10.6 (strict tight) and 20.3 -> 10.4 (strict
  // loose) at the same or lower J (docs/benchmarks.md, optimize).
  double acceptable_tolerance = 1e-2;
  int acceptable_iterations = 1;
  int lbfgs_memory = 6;               // Ipopt `limited_memory_max_history`
  // Ipopt `mu_oracle` of its adaptive barrier update. kAuto: probing (Mehrotra's predictor)
  // for the strict formulation, Ipopt's default quality function otherwise; on the ch. VI
  // pendulum's 100-trial rows probing halved the strict rows' evaluations with as good or
  // better J, and made the relaxed loose row much worse (docs/benchmarks.md, optimize).
  enum class MuOracle { kAuto, kQualityFunction, kProbing };
  MuOracle mu_oracle = MuOracle::kAuto;
  bool derivative_test = false;       // Ipopt's first-order derivative checker
  std::string output_file;            // Ipopt's log (derivative checker report), "" = none
};

// MATLAB patternsearch (R2023) defaults, in variables scaled to their bound width:
// InitialMeshSize 1, MeshExpansion 2, MeshContraction 0.5, MeshTolerance 1e-6,
// MaxFunctionEvaluations 2000*n, MaxIterations 100*n, UseCompletePoll false,
// PollMethod GPSPositiveBasis2N. Ours differ where noted.
struct PatternSearchOptions {
  // kGps2N: +-e_i (MATLAB's GPSPositiveBasis2N). kMadsOrthogonal: +- the columns of a seeded
  // random Householder basis, redrawn every iteration (OrthoMADS-style). kMadsConforming (ours,
  // the default): the same, except that polled variables within one mesh step of a bound keep
  // +-e_i (the poll set conforms to the nearby bounds, Lewis & Torczon's rule for bound
  // constraints) and the random basis spans the other variables.
  enum class Poll { kGps2N, kMadsOrthogonal, kMadsConforming };
  enum class Barrier { kExtreme, kProgressive };
  Poll poll = Poll::kMadsConforming;
  Barrier barrier = Barrier::kProgressive;
  double initial_mesh = 0.25;   // MATLAB 1: our variables are scaled to [0, 1], so 1 would
                                // jump from bound to bound
  double expansion = 2.0;
  double contraction = 0.5;
  // The stops (mesh_tolerance, stall_iterations, stall_tolerance) are unset by default, and then
  // depend on what follows the search: with a polish after it (the Frobenius norm with
  // SolverOptions::polish_iterations > 0; internal::Solve decides), the hand-over stops
  // kHandOver*: the search stops at a mesh of 3e-3 of the bound widths, or after 30 polls that
  // lowered no incumbent by 1e-3 of its value, and the polish, with exact derivatives, finishes
  // the design (on the ch. VI study: the pattern rows at half the evaluations, fewer trials at
  // a budget, and 4-8 % fewer strict tight starts within 1 % of the best: docs/benchmarks.md).
  // Without a polish (1-, inf- and 2-norms, or polish_iterations 0): MATLAB's MeshTolerance 1e-6
  // and our stall rule, kFinal*. A value set here applies either way.
  std::optional<double> mesh_tolerance;
  int max_evaluations = 0;      // 0: 2000 * n (MATLAB)
  int max_iterations = 0;       // 0: 100 * n (MATLAB)
  bool opportunistic = true;    // MATLAB UseCompletePoll = false
  // Ours (MATLAB has none): stop ("stalled"; converged when feasible) once no incumbent (the
  // feasible one's f, the infeasible one's h and f) fell by more than stall_tolerance times
  // its value over the last stall_iterations polls (0: off, MATLAB's budgets only).
  std::optional<int> stall_iterations;
  std::optional<double> stall_tolerance;
  static constexpr double kFinalMeshTolerance = 1e-6;
  static constexpr int kFinalStallIterations = 50;
  static constexpr double kFinalStallTolerance = 1e-4;
  static constexpr double kHandOverMeshTolerance = 3e-3;
  static constexpr int kHandOverStallIterations = 30;
  static constexpr double kHandOverStallTolerance = 1e-3;
  // The stops in force: each one set, else the hand-over (polished) or the final one.
  double MeshTolerance(bool polished) const {
    return mesh_tolerance.value_or(polished ? kHandOverMeshTolerance : kFinalMeshTolerance);
  }
  int StallIterations(bool polished) const {
    return stall_iterations.value_or(polished ? kHandOverStallIterations : kFinalStallIterations);
  }
  double StallTolerance(bool polished) const {
    return stall_tolerance.value_or(polished ? kHandOverStallTolerance : kFinalStallTolerance);
  }
  // Ours (a search step in GPS/MADS terms, MATLAB's SearchFcn): when the Nlp has variables with
  // a closed-form minimiser given the others (the relaxed formulation's free eigenvectors in
  // the Frobenius norm), they are not polled: a search step sets them to that minimiser at the
  // start and after every poll that moved an incumbent, and the budgets count the polled
  // variables only (n = polled). false: poll every variable.
  bool variable_projection = true;
  // Ours (a search step, MATLAB's SearchFcn, NOMAD's quadratic-model search): kModel, after a
  // poll that failed with all 2n points evaluated, fits a quadratic model of f in the polled
  // variables (central-difference gradient and curvatures from the poll points, BFGS-updated
  // between such polls) and linear models of the constraints (rows with equal bounds sorted,
  // so the strict formulation's eigenvalue rows are continuous), and evaluates the model's
  // constrained minimiser within 4 mesh sizes, clipped to the box, with one second-order
  // correction when that point is infeasible (without f's model, from an infeasible centre: a
  // model of h). From a feasible centre the last model is also tried before each poll, which is
  // skipped when its point is taken. Points are taken or rejected by the poll's barrier rules;
  // a taken one keeps the mesh. Poll points are then evaluated in full (their c feed the
  // constraint models). kModel is the default (with kMadsConforming: docs/kinds/optimize.md);
  // kNone: MATLAB's default, no search.
  enum class Search { kNone, kModel };
  Search search = Search::kModel;
  std::uint64_t seed = 1;       // MADS directions
};

struct CobylaOptions {
  double initial_step = 0.1;    // rho_begin as a fraction of each variable's scale
  double xtol_rel = 1e-8;
  double ftol_rel = 1e-12;
  int max_evaluations = 0;      // 0: 2000 * n
};

struct SolverOptions {
  double time_limit_s = 0;      // per solve, 0 = none (the job's deadline always applies)
  // After any backend, when the Nlp is a squared residual (gauss_newton()): Levenberg-Marquardt
  // steps on f from the backend's answer within the box and the constraints' linearisations
  // (with second-order corrections), each accepted only when it lowers f without raising the
  // violation beyond the start's or (phi_tolerance / 10)^2. Takes an exactly reachable target
  // from the backends' resolution (1e-4..1e-6) to round-off, and a design stopped near an active
  // eigenvalue constraint along it. Up to this many accepted steps; 0: off.
  int polish_iterations = 100;
  IpoptOptions ipopt;
  PatternSearchOptions pattern;
  CobylaOptions cobyla;
  // One line per rule, "field = value: rule"; false with `why` set on the first violation.
  bool IsValid(std::string* why) const;
};

struct IpoptDetails {
  int status = 0;               // Ipopt::ApplicationReturnStatus
  int iterations = 0;
  Eigen::VectorXd z_lower, z_upper, lambda;  // bound and constraint multipliers
};
struct PatternSearchDetails {
  double final_mesh = 0;
  int successful_polls = 0;
  bool phase_one = false;       // extreme barrier from an infeasible start
  int model_searches = 0;       // search: model, points evaluated
  int model_successes = 0;      // of which taken as a (better) incumbent
};
struct CobylaDetails {
  int nlopt_result = 0;         // nlopt_result
};
using BackendDetails = std::variant<std::monostate, IpoptDetails, PatternSearchDetails, CobylaDetails>;

struct SolverResult {
  SolveStatus status = SolveStatus::kNotSet;
  std::string raw_status;
  Eigen::VectorXd x;
  double f = 0;
  double violation = 0;         // Violation(nlp, x, c(x))
  int evaluations = 0;          // objective evaluations
  int iterations = 0;
  double seconds = 0;
  int polish_steps = 0;         // accepted polishing steps (included in evaluations and seconds)
  BackendDetails details;
};

class Backend {
 public:
  virtual ~Backend() = default;
  virtual BackendKind kind() const = 0;
  virtual Capabilities capabilities() const = 0;

  // Throws JobError(kUnsupported) when the backend cannot serve `nlp`. Never throws for a
  // numerical outcome: that is result->status.
  void Solve(const Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options,
             const JobContext& ctx, SolverResult* result) const;
  // Throws JobError(kUnsupported, path) when this backend cannot serve an Nlp like that.
  void CheckCapable(bool smooth, int constraints, const std::string& path) const;

 protected:
  virtual void DoSolve(const Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options,
                       const JobContext& ctx, SolverResult* result) const = 0;
};

std::unique_ptr<Backend> MakeBackend(BackendKind kind);

// Shared by backends: a stop reason from the job's cancel flag and deadline plus the solve's
// own time limit.
class StopWatch {
 public:
  StopWatch(const JobContext& ctx, double time_limit_s);
  bool ShouldStop() const;
  SolveStatus StopStatus() const;  // kCancelled or kTimedOut
  double Seconds() const;
  double Remaining() const;        // +inf when unlimited

 private:
  const JobContext& ctx_;
  double limit_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace modeshaper::optimize
