/* modeshaper server bus: the Fast DDS endpoints of one design server behind a C ABI.
 *
 * The Rust host (service/modeshaperd) links this library; this side knows nothing of Rust.
 * Callbacks run on Fast DDS listener threads and must return quickly. Every publish function
 * is thread-safe. Strings are NUL-terminated UTF-8 and are copied before a call returns.
 */
#ifndef MODESHAPER_BUS_SERVER_BUS_H_
#define MODESHAPER_BUS_SERVER_BUS_H_

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct msb_server msb_server;

/* The RTPS identity of a request sample (writer GUID + sequence number), opaque to the host;
 * handed back on the reply so that it carries related_sample_identity. */
typedef struct msb_sample_identity {
  uint8_t bytes[24];
  int valid;
} msb_sample_identity;

typedef struct msb_request {
  const uint8_t* job_id; /* 16 bytes */
  const char* client_id;
  const char* target;
  const char* kind;
  const char* job_json;
  size_t job_json_len;
  double deadline_s;
  msb_sample_identity identity;
} msb_request;

/* Values of the IDL enums (idl/modeshaper_bus.idl). */
enum { MSB_ACTION_CANCEL = 1 };
enum {
  MSB_STATE_QUEUED = 1,
  MSB_STATE_RUNNING = 2,
  MSB_STATE_SUCCEEDED = 3,
  MSB_STATE_FAILED = 4,
  MSB_STATE_CANCELLED = 5,
  MSB_STATE_TIMED_OUT = 6,
  MSB_STATE_REJECTED = 7
};
enum { MSB_OUTCOME_OK = 1, MSB_OUTCOME_ERROR = 2 };

typedef void (*msb_request_fn)(void* user, const msb_request* request);
typedef void (*msb_control_fn)(void* user, const uint8_t* job_id, int action, const char* client_id);

typedef struct msb_server_config {
  int domain;                /* < 0: $MODESHAPER_DDS_DOMAIN, else 0 */
  const char* server_id;     /* requests are content-filtered on target = server_id */
  const char* profiles_path; /* NULL or "": $MODESHAPER_DDS_PROFILES, else the embedded profiles */
  void* user;
  msb_request_fn on_request;
  msb_control_fn on_control;
} msb_server_config;

typedef struct msb_status {
  const uint8_t* job_id;
  const char* client_id;
  int state;
  double progress;
  const char* stage;
  const char* message;
} msb_status;

typedef struct msb_result {
  const uint8_t* job_id;
  const char* client_id;
  int outcome;
  const char* error_code;
  const char* error_message;
  const char* error_path;
  const char* result_json;
  size_t result_json_len;
  double wall_time_s;
  int from_store;
  const msb_sample_identity* related; /* may be NULL */
} msb_result;

typedef struct msb_server_info {
  const char* version;
  const char* engine_version;
  const char* kinds;
  uint32_t workers;
  uint32_t queue_capacity;
  uint32_t queued;
  uint32_t running;
  uint64_t completed;
  uint64_t max_request_bytes;
} msb_server_info;

/* Creates the participant and endpoints. NULL on failure with the reason in `error`. The
 * callbacks may fire before this returns. */
msb_server* msb_server_new(const msb_server_config* config, char* error, size_t error_len);

/* 0 on success, -1 when the sample could not be written. */
int msb_server_publish_status(msb_server* server, const msb_status* status);
int msb_server_publish_result(msb_server* server, const msb_result* result);
int msb_server_publish_info(msb_server* server, const msb_server_info* info);

/* Job status and result are written through generations of writers. Fast DDS gives a keyed
 * writer's instance entries back only on unregister or when the writer is deleted (the state
 * profiles allow 200 000 per writer), and in Fast DDS 2.9.1 unregistering each finished job
 * costs two more samples per job, a linear search of the writer history per acknowledged
 * unregister, GAPs for the holes it leaves, and now and then an instance the history loses
 * track of while its sample stays for good (unregister_instance: PRECONDITION_NOT_MET; every
 * periodic heartbeat then GAPs all sequence numbers written since, and readers process them
 * one by one). Deleting a whole generation frees its instances at once and leaves no holes.
 *
 * Starts the next generation: publishes go to it from now on (it was created one rotation
 * ahead, so readers have matched it); the former one is retired but keeps its samples
 * readable until msb_server_retire_state_writers. Returns the new current generation's
 * number (the first is 0), -1 when no new writers could be created (nothing changes) or after
 * stop. */
int64_t msb_server_rotate_state_writers(msb_server* server);

/* Unregisters job_id's (16 bytes) status and result instances in the writers of
 * `generation` (before a retired generation is deleted: readers free an instance when they
 * take its unregister, not when its writer goes). Returns a bit mask (1 status, 2 result
 * instance unregistered), -2 for an unknown generation, -1 after stop. */
int msb_server_release_job(msb_server* server, uint64_t generation, const uint8_t* job_id);

/* Deletes the retired writer generations numbered <= generation, with every sample and
 * instance they hold. Returns how many generations were deleted, -1 after stop. */
int msb_server_retire_state_writers(msb_server* server, uint64_t generation);

/* Number of job-request readers/writers matched so far (diagnostics). */
int msb_server_matched_clients(msb_server* server);

/* Stops the callbacks, disposes the server info and deletes every DDS entity; publishing
 * afterwards returns -1. Waits for publishes in progress on other threads. Idempotent. */
void msb_server_stop(msb_server* server);

/* msb_server_stop, then frees the handle. */
void msb_server_free(msb_server* server);

#ifdef __cplusplus
}
#endif

#endif /* MODESHAPER_BUS_SERVER_BUS_H_ */
