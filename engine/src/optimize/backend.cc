// The public, non-virtual half of every backend: capability check, option merge, reset.
#include "modeshaper/optimize/backend.h"

#include <cmath>

#include "optimize/backends.h"

namespace modeshaper::optimize {

std::string_view ToString(BackendKind k) {
  switch (k) {
    case BackendKind::kIpopt: return "ipopt";
    case BackendKind::kPatternSearch: return "pattern_search";
    case BackendKind::kCobyla: return "cobyla";
  }
  return "?";
}

bool SolverOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string msg) {
    *why = std::move(msg);
    return false;
  };
  if (!(time_limit_s >= 0)) return fail("time_limit_s = " + std::to_string(time_limit_s) + ": must be >= 0");
  if (!(ipopt.tolerance > 0)) return fail("ipopt.tolerance = " + std::to_string(ipopt.tolerance) + ": must be > 0");
  if (!(ipopt.constraint_tolerance > 0)) return fail("ipopt.constraint_tolerance: must be > 0");
  if (ipopt.max_iterations < 0) return fail("ipopt.max_iterations = " + std::to_string(ipopt.max_iterations) + ": must be >= 0");
  if (ipopt.lbfgs_memory < 1) return fail("ipopt.lbfgs_memory = " + std::to_string(ipopt.lbfgs_memory) + ": must be >= 1");
  if (!(ipopt.acceptable_tolerance > 0)) return fail("ipopt.acceptable_tolerance: must be > 0");
  if (ipopt.acceptable_iterations < 0 || ipopt.stall_iterations < 0) return fail("ipopt.acceptable_iterations / stall_iterations: must be >= 0");
  if (!(ipopt.stall_tolerance >= 0)) return fail("ipopt.stall_tolerance: must be >= 0");
  if (polish_iterations < 0) return fail("polish_iterations = " + std::to_string(polish_iterations) + ": must be >= 0");
  if (!(pattern.initial_mesh > 0 && pattern.initial_mesh <= 1)) return fail("pattern.initial_mesh: must be in (0, 1]");
  if (!(pattern.expansion >= 1)) return fail("pattern.expansion = " + std::to_string(pattern.expansion) + ": must be >= 1");
  if (!(pattern.contraction > 0 && pattern.contraction < 1)) return fail("pattern.contraction: must be in (0, 1)");
  if (pattern.mesh_tolerance && !(*pattern.mesh_tolerance > 0)) return fail("pattern.mesh_tolerance: must be > 0");
  if (pattern.max_evaluations < 0) return fail("pattern.max_evaluations: must be >= 0");
  if (pattern.max_iterations < 0) return fail("pattern.max_iterations: must be >= 0");
  if (pattern.stall_iterations && *pattern.stall_iterations < 0) return fail("pattern.stall_iterations: must be >= 0");
  if (pattern.stall_tolerance && !(*pattern.stall_tolerance >= 0)) return fail("pattern.stall_tolerance: must be >= 0");
  if (!(cobyla.initial_step > 0 && cobyla.initial_step <= 1)) return fail("cobyla.initial_step: must be in (0, 1]");
  if (!(cobyla.xtol_rel >= 0) || !(cobyla.ftol_rel >= 0)) return fail("cobyla.xtol_rel / ftol_rel: must be >= 0");
  if (cobyla.max_evaluations < 0) return fail("cobyla.max_evaluations: must be >= 0");
  return true;
}

void Backend::CheckCapable(bool smooth, int constraints, const std::string& path) const {
  const Capabilities cap = capabilities();
  if (cap.needs_derivatives && !smooth) {
    throw JobError(ErrorCode::kUnsupported, path,
                   std::string(ToString(kind())) +
                       " needs derivatives; the 1 and infinity norms are not differentiable: use pattern_search or cobyla");
  }
  if (!cap.nonlinear_constraints && constraints > 0) {
    throw JobError(ErrorCode::kUnsupported, path, std::string(ToString(kind())) + " cannot handle constraints");
  }
}

void Backend::Solve(const Nlp& nlp, const Eigen::VectorXd& x0, const SolverOptions& options, const JobContext& ctx,
                    SolverResult* result) const {
  CheckCapable(nlp.smooth(), nlp.constraints(), "/spec/backend");
  std::string why;
  if (!options.IsValid(&why)) throw JobError(ErrorCode::kInvalidSpec, "/spec/backend", why);
  if (x0.size() != nlp.variables()) throw JobError(ErrorCode::kInternal, "", "start has the wrong size");
  *result = SolverResult{};
  SolverOptions merged = options;
  // The job's deadline bounds every solve.
  if (ctx.options().time_limit_s > 0) {
    const double left = std::max(ctx.options().time_limit_s - ctx.ElapsedSeconds(), 1e-3);
    merged.time_limit_s = merged.time_limit_s > 0 ? std::min(merged.time_limit_s, left) : left;
  }
  const auto start = std::chrono::steady_clock::now();
  DoSolve(nlp, x0, merged, ctx, result);
  result->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (result->status == SolveStatus::kNotSet) result->status = SolveStatus::kDiverged;
}

std::unique_ptr<Backend> MakeBackend(BackendKind kind) {
  switch (kind) {
    case BackendKind::kIpopt: return internal::MakeIpoptBackend();
    case BackendKind::kPatternSearch: return internal::MakePatternSearch();
    case BackendKind::kCobyla: return internal::MakeCobylaBackend();
  }
  return nullptr;
}

StopWatch::StopWatch(const JobContext& ctx, double time_limit_s)
    : ctx_(ctx), limit_(time_limit_s), start_(std::chrono::steady_clock::now()) {}

double StopWatch::Seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

double StopWatch::Remaining() const {
  return limit_ > 0 ? limit_ - Seconds() : std::numeric_limits<double>::infinity();
}

bool StopWatch::ShouldStop() const { return ctx_.ShouldStop() || Remaining() <= 0; }

SolveStatus StopWatch::StopStatus() const { return ctx_.Cancelled() ? SolveStatus::kCancelled : SolveStatus::kTimedOut; }

}  // namespace modeshaper::optimize
