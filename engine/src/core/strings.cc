#include "modeshaper/error.h"
#include "modeshaper/status.h"

namespace modeshaper {

std::string_view ToString(ErrorCode code) {
  switch (code) {
    case ErrorCode::kNotSet: return "not_set";
    case ErrorCode::kInvalidJson: return "invalid_json";
    case ErrorCode::kInvalidSpec: return "invalid_spec";
    case ErrorCode::kUnknownKind: return "unknown_kind";
    case ErrorCode::kNonFinite: return "non_finite";
    case ErrorCode::kOddStateCount: return "odd_state_count";
    case ErrorCode::kTooManyHarmonics: return "too_many_harmonics";
    case ErrorCode::kSingularEigenvectors: return "singular_eigenvectors";
    case ErrorCode::kNotReal: return "not_real";
    case ErrorCode::kInconsistentConstraints: return "inconsistent_constraints";
    case ErrorCode::kRepeatedEigenvalues: return "repeated_eigenvalues";
    case ErrorCode::kZeroEigenvector: return "zero_eigenvector";
    case ErrorCode::kResonantInput: return "resonant_input";
    case ErrorCode::kTooLarge: return "too_large";
    case ErrorCode::kConflict: return "conflict";
    case ErrorCode::kBusy: return "busy";
    case ErrorCode::kCancelled: return "cancelled";
    case ErrorCode::kTimedOut: return "timed_out";
    case ErrorCode::kUnsupported: return "unsupported";
    case ErrorCode::kInternal: return "internal";
  }
  return "internal";
}

std::string_view ToString(SolveStatus status) {
  switch (status) {
    case SolveStatus::kNotSet: return "not_set";
    case SolveStatus::kConverged: return "converged";
    case SolveStatus::kPhiNotMet: return "phi_not_met";
    case SolveStatus::kIterationLimit: return "iteration_limit";
    case SolveStatus::kTimedOut: return "timed_out";
    case SolveStatus::kCancelled: return "cancelled";
    case SolveStatus::kSingular: return "singular";
    case SolveStatus::kDiverged: return "diverged";
    case SolveStatus::kInfeasible: return "infeasible";
  }
  return "not_set";
}

}  // namespace modeshaper
