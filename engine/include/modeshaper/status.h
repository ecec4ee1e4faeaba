#pragma once
// Why a numerical solve ended. Starts at "not set" so nothing defaults to success.
#include <string_view>

namespace modeshaper {

enum class SolveStatus {
  kNotSet = 0,
  kConverged,        // met its tolerance
  kPhiNotMet,        // converged, but an unspecified eigenvalue is above phi
  kIterationLimit,   // ran out of iterations or evaluations
  kTimedOut,         // ran out of wall time
  kCancelled,        // the job's cancel flag was raised
  kSingular,         // a linear system could not be solved
  kDiverged,         // the iterate grew without bound or became non-finite
  kInfeasible,       // no point satisfies the constraints
};

std::string_view ToString(SolveStatus status);

}  // namespace modeshaper
