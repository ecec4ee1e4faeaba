/* Runs a job through the installed C ABI. */
#include <stdio.h>
#include <string.h>

#include "modeshaper/c_api.h"

int main(void) {
  const char* job = "{\"kind\":\"specify\",\"spec\":{\"period\":2,\"trajectories\":[{\"waveform\":\"sine\"},"
                    "{\"waveform\":\"sine\",\"phase\":1}]}}";
  char* out = ms_run_job(job, strlen(job), NULL, NULL, NULL);
  int ok = out != NULL && strstr(out, "\"status\":\"ok\"") != NULL;
  printf("consumer_c: %s (engine %s)\n", ok ? "ok" : "FAILED", ms_version());
  ms_string_free(out);
  return ok ? 0 : 1;
}
