#pragma once
// Running a job: JSON in, JSON out. A job is
//   {"kind": "<name>", "spec": {...}, "options": {"threads", "seed", "time_limit_s"}}
// and its result carries the engine version, the job hash, timings and the kind's output.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "modeshaper/error.h"
#include "modeshaper/job_hash.h"
#include "modeshaper/io/reader.h"

namespace modeshaper {

// Job-wide options, validated before any numerics run.
struct JobOptions {
  int threads = 1;                 // worker threads a kind may use (Monte Carlo trials, ...)
  std::uint64_t seed = 1;          // every random draw of the job derives from this
  double time_limit_s = 0;         // 0 = none
};

// What a running kind sees of the outside world: progress out, cancel and deadline in.
class JobContext {
 public:
  using ProgressFn = std::function<void(double fraction, std::string_view stage)>;

  JobContext() = default;
  JobContext(JobOptions options, ProgressFn progress, const std::atomic<int>* cancel_flag);

  const JobOptions& options() const { return options_; }
  // True once the cancel flag is raised or the deadline has passed.
  bool ShouldStop() const;
  bool Cancelled() const;
  bool TimedOut() const;
  // Throws JobError(kCancelled / kTimedOut) when the job should stop.
  void CheckStop() const;
  void Progress(double fraction, std::string_view stage) const;
  double ElapsedSeconds() const;

 private:
  JobOptions options_;
  ProgressFn progress_;
  const std::atomic<int>* cancel_flag_ = nullptr;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// One job kind: reads and validates its spec, then computes. Both may throw JobError.
struct JobKind {
  std::string name;
  std::string summary;
  // Parses the spec fully and throws on the first invalid field; does no numerics.
  std::function<void(const Reader& spec)> validate;
  std::function<Json(const Reader& spec, JobContext& ctx)> run;
};

const std::vector<JobKind>& JobKinds();
const JobKind* FindJobKind(std::string_view name);

// JobHash (SHA-256 of the canonical text of kind + spec + options) is in job_hash.h.

// Runs a job and never throws: failures come back as {"status":"error","error":{...}}.
Json RunJob(const Json& job, const JobContext::ProgressFn& progress = {},
            const std::atomic<int>* cancel_flag = nullptr);
// Parses and validates only.
Json ValidateJob(const Json& job);
// Same, from text (reports invalid JSON as a typed error).
Json RunJobText(std::string_view text, const JobContext::ProgressFn& progress = {},
                const std::atomic<int>* cancel_flag = nullptr);
Json ValidateJobText(std::string_view text);

Json ErrorJson(const Error& error);

}  // namespace modeshaper
