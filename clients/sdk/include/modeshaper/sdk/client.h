#pragma once
// modeshaper C++ SDK: submit engine jobs to design servers over DDS.
//
//   modeshaper::sdk::Client client({.client_id = "planner-1"});
//   client.WaitForServers(1, std::chrono::seconds(5));
//   modeshaper::sdk::Job job = client.Submit(spec::Job("specify", spec), {});
//   modeshaper::sdk::Outcome out = job.Wait(std::chrono::seconds(30));
//
// Results and statuses are keyed durable state on the bus: a client that starts after its job
// finished (or resubmits the same job id after a restart) still receives the result.
// Callbacks (progress) run on Fast DDS listener threads: keep them short.
#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace modeshaper::sdk {

using JobId = std::array<std::uint8_t, 16>;
std::string ToHex(const JobId& id);
std::optional<JobId> ParseJobId(const std::string& hex);
JobId NewJobId();
// The top-level "kind" of a job document, "" if the text is not a JSON object with a string
// kind (what Submit sends as the request's kind).
std::string TopLevelKind(const std::string& job_json);
// The engine's "job_hash" at the top of a result document, "" when there is none.
std::string AnswerJobHash(const std::string& result_json);
// The job_hash the engine gives this job text ("" when the text is not a JSON object, or
// cannot be hashed: the engine then has no hash either).
std::string ExpectedJobHash(const std::string& job_json);

// How a client took its answers: by the request's sample identity, by the job hash (answers
// to another request with this id: a retry, a republish after a server restart), without a
// hash (the server's own answers: conflict, busy, rejections), and refused (an answer to an
// earlier, different job under the same id).
struct AnswerChecks {
  std::uint64_t by_identity = 0, by_hash = 0, without_hash = 0, refused = 0;
};

enum class JobState { kUnset, kQueued, kRunning, kSucceeded, kFailed, kCancelled, kTimedOut, kRejected };
const char* ToString(JobState s);
bool IsFinal(JobState s);

struct ServerInfo {
  std::string server_id;
  std::string version;
  std::string engine_version;
  std::vector<std::string> kinds;
  std::uint32_t workers = 0;
  std::uint32_t queue_capacity = 0;
  std::uint32_t queued = 0;
  std::uint32_t running = 0;
  std::uint64_t completed = 0;
  std::uint64_t max_request_bytes = 0;
  bool Serves(const std::string& kind) const;
  // Waiting plus running jobs per worker: how the SDK picks the least loaded server.
  double Load() const;
};

struct Status {
  JobState state = JobState::kUnset;
  double progress = 0;
  std::string stage;
  std::string message;
  std::string server_id;
};

// The answer to a job. `ok` is true when the engine produced a result; otherwise error_code
// names why (the engine's codes such as invalid_spec, or the service's: busy, conflict,
// too_large, unknown_target, timeout (no answer within the wait), ...).
struct Outcome {
  JobId job_id{};
  bool ok = false;
  JobState state = JobState::kUnset;
  std::string error_code;
  std::string error_message;
  std::string error_path;
  std::string result_json;
  std::string server_id;
  double wall_time_s = 0;
  bool from_store = false;
};

using ProgressFn = std::function<void(const Status&)>;

struct ClientOptions {
  std::string client_id;          // empty: "<user>@<host>:<pid>"
  int domain = -1;                // < 0: $MODESHAPER_DDS_DOMAIN, else 0
  std::string profiles;           // Fast DDS XML; empty: $MODESHAPER_DDS_PROFILES, else embedded
  bool only_own_jobs = true;      // content-filter statuses and results on client_id
  std::chrono::milliseconds discovery_timeout{5000};
};

struct SubmitOptions {
  std::string target;             // server id; empty: the least loaded server serving the kind
  std::optional<JobId> job_id;    // empty: a fresh random id
  double deadline_s = 0;          // run-time budget; 0: the server's limit
  // Called for each status the server publishes for the job (queued, running with progress,
  // the final state). A job answered within the server's status_delay_ms has no status: its
  // Outcome (the future) is the only answer, and Job::status() takes its state from it.
  ProgressFn progress;
};

class Client;

// A submitted job: a future for its outcome plus its live status.
class Job {
 public:
  Job() = default;
  const JobId& id() const { return id_; }
  const std::string& target() const { return target_; }
  std::shared_future<Outcome> future() const { return future_; }
  // The outcome, or error_code "timeout" when none arrived in time (the job may still run).
  Outcome Wait(std::chrono::milliseconds timeout) const;
  Status status() const;
  // Asks the server to stop the job; the outcome then says "cancelled" (unless the job
  // finished first). True when the server acknowledged the request within `timeout`.
  bool Cancel(std::chrono::milliseconds timeout = std::chrono::seconds(5)) const;

 private:
  friend class Client;
  struct Pending;
  JobId id_{};
  std::string target_;
  std::shared_future<Outcome> future_;
  std::shared_ptr<Pending> pending_;
  Client* client_ = nullptr;
};

class Client {
 public:
  // Throws std::runtime_error when the DDS participant cannot be created.
  explicit Client(ClientOptions options = {});
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  const std::string& client_id() const;
  AnswerChecks answer_checks() const;

  // Live servers (liveliness not lost), sorted by id.
  std::vector<ServerInfo> Servers() const;
  bool WaitForServers(std::size_t count, std::chrono::milliseconds timeout) const;

  // Sends a job (whole engine job JSON: {"kind", "spec", "options"}). Problems found before
  // sending (no server, unknown target, kind not served) come back as a ready outcome.
  Job Submit(const std::string& job_json, const SubmitOptions& options);

  // Submits and waits; when the server is busy, disappears or does not answer within
  // `attempt_timeout`, resubmits the same job id to another live server (up to `attempts`).
  // When the target restarts under the same server id while a job waits (a new participant
  // announces it), the job is resubmitted there at once (the restarted server answers from its
  // store or runs it), without spending an attempt; at most 8 times per call.
  Outcome Run(const std::string& job_json, SubmitOptions options, std::chrono::milliseconds attempt_timeout,
              int attempts = 3);

  // Sends a cancel to `target` once its control reader is matched and waits until the server
  // acknowledges it (reliable delivery). False when that did not happen within `timeout`.
  bool Cancel(const JobId& id, const std::string& target,
              std::chrono::milliseconds timeout = std::chrono::seconds(5));

  // The result the bus holds for a job id (any client's, when only_own_jobs is false).
  std::optional<Outcome> Lookup(const JobId& id, std::chrono::milliseconds timeout);
  // Its state: from its result once there is one (progress 1), else its last status. A job that
  // ends within the server's status_delay_ms has no status, only its result.
  std::optional<Status> LookupStatus(const JobId& id, std::chrono::milliseconds timeout);

 private:
  friend class Job;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace modeshaper::sdk
