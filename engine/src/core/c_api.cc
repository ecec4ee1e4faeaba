#include "modeshaper/c_api.h"

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <string>

#include "modeshaper/job.h"
#include "modeshaper/version.h"

struct ms_cancel_token {
  std::atomic<int> flag{0};
};

namespace {

char* Dup(const std::string& s) {
  char* out = static_cast<char*>(std::malloc(s.size() + 1));
  if (out == nullptr) return nullptr;
  std::memcpy(out, s.data(), s.size());
  out[s.size()] = '\0';
  return out;
}

std::string InternalError(const char* what) {
  modeshaper::Json j = {{"engine_version", MODESHAPER_VERSION},
                        {"status", "error"},
                        {"wall_time_s", 0.0},
                        {"error", modeshaper::ErrorJson({modeshaper::ErrorCode::kInternal, what, ""})}};
  return j.dump();
}

// Results may carry non-UTF-8 bytes copied from a job's strings; replace rather than throw.
std::string Dump(const modeshaper::Json& j) {
  return j.dump(-1, ' ', false, modeshaper::Json::error_handler_t::replace);
}

}  // namespace

extern "C" {

ms_cancel_token* ms_cancel_token_new(void) { return new (std::nothrow) ms_cancel_token(); }
void ms_cancel_token_cancel(ms_cancel_token* token) {
  if (token != nullptr) token->flag.store(1);
}
int ms_cancel_token_is_cancelled(const ms_cancel_token* token) {
  return token != nullptr && token->flag.load() != 0;
}
void ms_cancel_token_free(ms_cancel_token* token) { delete token; }

char* ms_run_job(const char* job_json, size_t length, ms_progress_fn progress, void* user_data,
                 const ms_cancel_token* cancel) {
  try {
    if (job_json == nullptr) return Dup(InternalError("ms_run_job: job_json is NULL"));
    modeshaper::JobContext::ProgressFn fn;
    if (progress != nullptr) {
      fn = [progress, user_data](double f, std::string_view stage) {
        std::string s(stage);
        progress(user_data, f, s.c_str());
      };
    }
    auto result = modeshaper::RunJobText(std::string_view(job_json, length), fn,
                                         cancel != nullptr ? &cancel->flag : nullptr);
    return Dup(Dump(result));
  } catch (const std::exception& e) {
    return Dup(InternalError(e.what()));
  } catch (...) {
    return Dup(InternalError("unknown exception"));
  }
}

char* ms_validate_job(const char* job_json, size_t length) {
  try {
    if (job_json == nullptr) return Dup(InternalError("ms_validate_job: job_json is NULL"));
    return Dup(Dump(modeshaper::ValidateJobText(std::string_view(job_json, length))));
  } catch (const std::exception& e) {
    return Dup(InternalError(e.what()));
  } catch (...) {
    return Dup(InternalError("unknown exception"));
  }
}

char* ms_job_kinds(void) {
  try {
    modeshaper::Json out = modeshaper::Json::array();
    for (const auto& k : modeshaper::JobKinds()) out.push_back({{"name", k.name}, {"summary", k.summary}});
    return Dup(out.dump());
  } catch (...) {
    return Dup("[]");
  }
}

const char* ms_version(void) { return MODESHAPER_VERSION; }

void ms_string_free(char* s) { std::free(s); }

}  // extern "C"
