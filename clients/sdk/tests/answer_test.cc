// The SDK against a scripted server (the service's own bus shim, driven by this test): an
// answer that belongs to an earlier job under the same id is not taken as this job's.
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "modeshaper/bus/server_bus.h"
#include "modeshaper/sdk/client.h"

namespace {

using namespace std::chrono_literals;
namespace sdk = modeshaper::sdk;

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
};

int Domain() { return 150 + static_cast<int>(getpid() % 40); }

int Answer(msb_server* server, const Seen& to, const std::string& client, const std::string& result_json,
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

bool WaitFor(const std::function<bool()>& done, std::chrono::milliseconds limit = 10s) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(5ms);
  }
  return true;
}

TEST(Answers, AnAnswerToAnEarlierJobUnderTheSameIdIsNotTaken) {
  Script script;
  msb_server_config config{};
  config.domain = Domain();
  config.server_id = "scripted";
  config.user = &script;
  config.on_request = &Script::OnRequest;
  config.on_control = &Script::OnControl;
  char error[512] = {0};
  msb_server* server = msb_server_new(&config, error, sizeof error);
  ASSERT_NE(server, nullptr) << error;
  msb_server_info info{};
  info.version = "test";
  info.engine_version = "0.1.0";
  info.kinds = "simulate";
  info.workers = 1;
  info.queue_capacity = 8;
  info.max_request_bytes = 1 << 20;
  ASSERT_EQ(msb_server_publish_info(server, &info), 0);

  sdk::ClientOptions options;
  options.client_id = "answer-test";
  options.domain = config.domain;
  sdk::Client client(options);
  ASSERT_TRUE(client.WaitForServers(1, 10s));

  const std::string job = R"({"kind":"simulate","spec":{"duration":1.0}})";
  const std::string hash = sdk::ExpectedJobHash(job);
  sdk::SubmitOptions submit;
  submit.target = "scripted";
  submit.job_id = sdk::NewJobId();

  // 1. An earlier job's answer (another hash, no related identity: as republished after a
  //    restart) is refused; the same job's (its hash) is taken.
  sdk::Job first = client.Submit(job, submit);
  const Seen r1 = script.Next();
  EXPECT_EQ(r1.job_json, job);
  ASSERT_EQ(Answer(server, r1, options.client_id, R"({"engine_version":"0.1.0","job_hash":"sha256:00","status":"ok"})", nullptr), 0);
  ASSERT_TRUE(WaitFor([&] { return client.answer_checks().refused == 1; })) << "the stale answer never arrived";
  EXPECT_NE(first.future().wait_for(100ms), std::future_status::ready);
  const std::string right = R"({"engine_version":"0.1.0","job_hash":")" + hash + R"(","status":"ok"})";
  ASSERT_EQ(Answer(server, r1, options.client_id, right, nullptr), 0);
  sdk::Outcome o = first.Wait(10s);
  EXPECT_TRUE(o.ok);
  EXPECT_EQ(o.result_json, right);
  EXPECT_EQ(client.answer_checks().by_hash, 1u);

  // 2. An answer to this very request (its related identity) is taken whatever it holds.
  submit.job_id = sdk::NewJobId();
  sdk::Job second = client.Submit(job, submit);
  const Seen r2 = script.Next();
  ASSERT_EQ(Answer(server, r2, options.client_id, R"({"job_hash":"sha256:11","status":"ok"})", &r2.identity), 0);
  EXPECT_TRUE(second.Wait(10s).ok);
  EXPECT_EQ(client.answer_checks().by_identity, 1u);

  // 3. The server's own answer (no engine hash: a conflict) is taken.
  submit.job_id = sdk::NewJobId();
  sdk::Job third = client.Submit(job, submit);
  const Seen r3 = script.Next();
  ASSERT_EQ(Answer(server, r3, options.client_id, "", nullptr, MSB_OUTCOME_ERROR, "conflict"), 0);
  o = third.Wait(10s);
  EXPECT_EQ(o.error_code, "conflict");
  const sdk::AnswerChecks checks = client.answer_checks();
  EXPECT_EQ(checks.without_hash, 1u);
  EXPECT_EQ(checks.refused, 1u);
  msb_server_free(server);
}

}  // namespace
