// A scripted server for the SDK's tests: the service's own bus shim, driven by the test
// (requests queued as they come, answers written by the test).
#ifndef MODESHAPER_SDK_TESTS_SCRIPTED_SERVER_H_
#define MODESHAPER_SDK_TESTS_SCRIPTED_SERVER_H_

#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "modeshaper/bus/server_bus.h"

namespace scripted {

using namespace std::chrono_literals;

struct Seen {
  std::string job_json;
  msb_sample_identity identity{};
  std::array<std::uint8_t, 16> id{};
};

struct Script {
  std::mutex mu;
  std::condition_variable cv;
  std::deque<Seen> requests;
  static void OnRequest(void* user, const msb_request* r) {
    auto* s = static_cast<Script*>(user);
    Seen seen;
    seen.job_json.assign(r->job_json, r->job_json_len);
    seen.identity = r->identity;
    std::copy(r->job_id, r->job_id + 16, seen.id.begin());
    std::lock_guard<std::mutex> lock(s->mu);
    s->requests.push_back(seen);
    s->cv.notify_all();
  }
  static void OnControl(void*, const std::uint8_t*, int, const char*) {}
  Seen Next() {
    std::unique_lock<std::mutex> lock(mu);
    EXPECT_TRUE(cv.wait_for(lock, 10s, [&] { return !requests.empty(); })) << "no request came";
    if (requests.empty()) return {};
    Seen s = requests.front();
    requests.pop_front();
    return s;
  }
  std::size_t Waiting() {
    std::lock_guard<std::mutex> lock(mu);
    return requests.size();
  }
};

// A domain of the test's own (tests run in parallel).
inline int Domain() { return 150 + static_cast<int>(getpid() % 40); }

// A server under `id` on `domain` answering through `script`, with its server info published
// (nullptr and the reason in `error` when it cannot start).
inline msb_server* Start(Script* script, const char* id, int domain, std::string* error) {
  msb_server_config config{};
  config.domain = domain;
  config.server_id = id;
  config.user = script;
  config.on_request = &Script::OnRequest;
  config.on_control = &Script::OnControl;
  char why[512] = {0};
  msb_server* server = msb_server_new(&config, why, sizeof why);
  if (server == nullptr) {
    *error = why;
    return nullptr;
  }
  msb_server_info info{};
  info.version = "test";
  info.engine_version = "0.1.0";
  info.kinds = "simulate";
  info.workers = 1;
  info.queue_capacity = 8;
  info.max_request_bytes = 1 << 20;
  if (msb_server_publish_info(server, &info) != 0) {
    *error = "cannot publish the server info";
    msb_server_free(server);
    return nullptr;
  }
  return server;
}

inline int Answer(msb_server* server, const Seen& to, const std::string& client, const std::string& result_json,
                  const msb_sample_identity* related, int outcome = MSB_OUTCOME_OK, const char* code = "") {
  msb_result r{};
  r.job_id = to.id.data();
  r.client_id = client.c_str();
  r.outcome = outcome;
  r.error_code = code;
  r.error_message = "";
  r.error_path = "";
  r.result_json = result_json.c_str();
  r.result_json_len = result_json.size();
  r.related = related;
  return msb_server_publish_result(server, &r);
}

inline bool WaitFor(const std::function<bool()>& done, std::chrono::milliseconds limit = 10s) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

}  // namespace scripted

#endif  // MODESHAPER_SDK_TESTS_SCRIPTED_SERVER_H_
