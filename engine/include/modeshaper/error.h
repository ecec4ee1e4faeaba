#pragma once
// Typed errors. A job that cannot start reports an ErrorCode with a human message and a JSON
// pointer into the job naming the offending field. Numerical outcomes are not errors: they are
// statuses in the result (see status.h).
#include <stdexcept>
#include <string>
#include <string_view>

namespace modeshaper {

// Why a job never started, or stopped without a result. Starts at an explicit "not set".
enum class ErrorCode {
  kNotSet = 0,
  kInvalidJson,            // the job text is not JSON
  kInvalidSpec,            // a field is missing, of the wrong type, or out of range
  kUnknownKind,            // "kind" names no job kind
  kNonFinite,              // NaN or Inf in an input
  kOddStateCount,          // the method needs conjugate pairs (even N)
  kTooManyHarmonics,       // H > N/2 or H > samples/2
  kSingularEigenvectors,   // X is singular or ill-conditioned
  kNotReal,                // X Lambda X^-1 is not real within tolerance
  kInconsistentConstraints,// linear equalities contradict each other or fixed entries
  kRepeatedEigenvalues,    // the method needs distinct eigenvalues
  kZeroEigenvector,        // a target eigenvector is zero
  kResonantInput,          // an input frequency sits on an eigenvalue
  kTooLarge,               // the job exceeds a size limit
  kConflict,               // same job id, different spec (service)
  kBusy,                   // admission queue is full (service)
  kCancelled,              // the cancel flag was raised
  kTimedOut,               // the job's time limit passed
  kUnsupported,            // a valid request this build cannot serve
  kInternal,               // a bug: reported, never a crash
};

std::string_view ToString(ErrorCode code);

struct Error {
  ErrorCode code = ErrorCode::kNotSet;
  std::string message;
  std::string path;  // JSON pointer into the job, "" when the job as a whole is at fault
};

// Thrown for configuration errors before (or instead of) any numerics.
class JobError : public std::runtime_error {
 public:
  JobError(ErrorCode code, std::string path, std::string message)
      : std::runtime_error(message), error_{code, std::move(message), std::move(path)} {}
  const Error& error() const { return error_; }

 private:
  Error error_;
};

}  // namespace modeshaper
