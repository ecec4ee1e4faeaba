/* modeshaper engine C ABI: job JSON in, result JSON out.
 *
 * Every function is safe to call from any thread; no C++ exception crosses this boundary.
 * Strings returned by the engine are NUL-terminated UTF-8 allocated by the engine and must be
 * released with ms_string_free. A failed job is still a result: {"status": "error",
 * "error": {"code", "message", "path"}}.
 */
#ifndef MODESHAPER_C_API_H_
#define MODESHAPER_C_API_H_

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Raised (from any thread) to ask a running job to stop at its next check point. */
typedef struct ms_cancel_token ms_cancel_token;

ms_cancel_token* ms_cancel_token_new(void);
void ms_cancel_token_cancel(ms_cancel_token* token);
int ms_cancel_token_is_cancelled(const ms_cancel_token* token);
void ms_cancel_token_free(ms_cancel_token* token);

/* Progress: fraction in [0, 1] and a short stage name; called on the job's thread. */
typedef void (*ms_progress_fn)(void* user_data, double fraction, const char* stage);

/* Runs a job. `job_json` need not be NUL-terminated; `cancel` and `progress` may be NULL. */
char* ms_run_job(const char* job_json, size_t length, ms_progress_fn progress, void* user_data,
                 const ms_cancel_token* cancel);

/* Parses and validates a job without running it. */
char* ms_validate_job(const char* job_json, size_t length);

/* The job kinds this engine serves, as a JSON array of {"name", "summary"}. */
char* ms_job_kinds(void);

/* Engine version, e.g. "0.1.0" (static storage, do not free). */
const char* ms_version(void);

void ms_string_free(char* s);

#ifdef __cplusplus
}
#endif

#endif /* MODESHAPER_C_API_H_ */
