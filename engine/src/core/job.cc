#include "modeshaper/job.h"

#include <cmath>

#include "core/kinds.h"
#include "modeshaper/version.h"

namespace modeshaper {

JobContext::JobContext(JobOptions options, ProgressFn progress, const std::atomic<int>* cancel_flag)
    : options_(options), progress_(std::move(progress)), cancel_flag_(cancel_flag) {}

bool JobContext::Cancelled() const {
  return cancel_flag_ != nullptr && cancel_flag_->load(std::memory_order_relaxed) != 0;
}

bool JobContext::TimedOut() const {
  return options_.time_limit_s > 0 && ElapsedSeconds() > options_.time_limit_s;
}

bool JobContext::ShouldStop() const { return Cancelled() || TimedOut(); }

void JobContext::CheckStop() const {
  if (Cancelled()) throw JobError(ErrorCode::kCancelled, "", "job cancelled");
  if (TimedOut()) {
    throw JobError(ErrorCode::kTimedOut, "/options/time_limit_s",
                   "job exceeded its time limit of " + std::to_string(options_.time_limit_s) + " s");
  }
}

void JobContext::Progress(double fraction, std::string_view stage) const {
  if (progress_) progress_(std::clamp(fraction, 0.0, 1.0), stage);
}

double JobContext::ElapsedSeconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

const std::vector<JobKind>& JobKinds() {
  static const std::vector<JobKind> kinds = internal::BuiltinKinds();
  return kinds;
}

const JobKind* FindJobKind(std::string_view name) {
  for (const auto& k : JobKinds())
    if (k.name == name) return &k;
  return nullptr;
}

Json ErrorJson(const Error& error) {
  return {{"code", std::string(ToString(error.code))}, {"message", error.message}, {"path", error.path}};
}

namespace {

JobOptions ReadOptions(const Reader& job) {
  JobOptions o;
  auto r = job.Find("options");
  if (!r) return o;
  r->OnlyKeys({"threads", "seed", "time_limit_s"});
  o.threads = static_cast<int>(r->IntegerIn("threads", 1, 256, 1));
  if (auto s = r->Find("seed")) {
    long long v = s->Integer();
    if (v < 0) s->Fail("= " + std::to_string(v) + ": must be >= 0");
    o.seed = static_cast<std::uint64_t>(v);
  }
  o.time_limit_s = r->Number("time_limit_s", 0.0);
  if (o.time_limit_s < 0) r->At("time_limit_s").Fail("must be >= 0");
  return o;
}

const JobKind& ReadKind(const Reader& job) {
  job.OnlyKeys({"kind", "spec", "options", "id", "label"});
  Reader kind = job.At("kind");
  std::string name = kind.String();
  const JobKind* k = FindJobKind(name);
  if (k == nullptr) {
    std::string known;
    for (const auto& kk : JobKinds()) known += (known.empty() ? "" : ", ") + kk.name;
    kind.Fail("unknown job kind '" + name + "' (known: " + known + ")", ErrorCode::kUnknownKind);
  }
  return *k;
}

Json Envelope(const Json& job) {
  Json out = {{"engine_version", MODESHAPER_VERSION}};
  if (job.is_object()) {
    out["kind"] = job.value("kind", Json());
    out["job_hash"] = JobHash(job);
  }
  return out;
}

}  // namespace

Json ValidateJob(const Json& job) {
  Json out = Envelope(job);
  try {
    Reader root(job, "");
    const JobKind& kind = ReadKind(root);
    ReadOptions(root);
    kind.validate(root.At("spec"));
    out["status"] = "valid";
  } catch (const JobError& e) {
    out["status"] = "error";
    out["error"] = ErrorJson(e.error());
  }
  return out;
}

Json RunJob(const Json& job, const JobContext::ProgressFn& progress,
            const std::atomic<int>* cancel_flag) {
  Json out = Envelope(job);
  auto t0 = std::chrono::steady_clock::now();
  try {
    Reader root(job, "");
    const JobKind& kind = ReadKind(root);
    JobOptions options = ReadOptions(root);
    Reader spec = root.At("spec");
    kind.validate(spec);
    JobContext ctx(options, progress, cancel_flag);
    ctx.Progress(0.0, "started");
    out["result"] = kind.run(spec, ctx);
    ctx.Progress(1.0, "done");
    out["status"] = "ok";
    out["seed"] = options.seed;
  } catch (const JobError& e) {
    out["status"] = "error";
    out["error"] = ErrorJson(e.error());
  } catch (const std::bad_alloc&) {
    out["status"] = "error";
    out["error"] = ErrorJson({ErrorCode::kTooLarge, "out of memory while running the job", ""});
  } catch (const std::exception& e) {
    out["status"] = "error";
    out["error"] = ErrorJson({ErrorCode::kInternal, std::string("internal error: ") + e.what(), ""});
  }
  out["wall_time_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

namespace {

// The result for text that is not JSON at all (an object that is not a job is RunJob's to judge).
// The parser's message says where (line, column) and why, e.g. a NaN, Inf or 1e999 literal,
// which JSON cannot carry.
Json InvalidJsonResult(const std::string& why) {
  return {{"engine_version", MODESHAPER_VERSION},
          {"status", "error"},
          {"wall_time_s", 0.0},
          {"error", ErrorJson({ErrorCode::kInvalidJson, "job text is not valid JSON: " + why, ""})}};
}

// Parses job text; on failure returns false with the parser's explanation.
bool ParseJobText(std::string_view text, Json* job, std::string* why) {
  try {
    *job = Json::parse(text);
    return true;
  } catch (const Json::exception& e) {  // parse_error, or out_of_range for 1e999
    std::string what = e.what();
    const auto cut = what.find("] ");  // drop nlohmann's "[json.exception.parse_error.101] "
    *why = cut == std::string::npos ? what : what.substr(cut + 2);
    return false;
  }
}

}  // namespace

Json RunJobText(std::string_view text, const JobContext::ProgressFn& progress,
                const std::atomic<int>* cancel_flag) {
  Json job;
  std::string why;
  return ParseJobText(text, &job, &why) ? RunJob(job, progress, cancel_flag) : InvalidJsonResult(why);
}

Json ValidateJobText(std::string_view text) {
  Json job;
  std::string why;
  return ParseJobText(text, &job, &why) ? ValidateJob(job) : InvalidJsonResult(why);
}

}  // namespace modeshaper
