// The SDK against a scripted server (the service's own bus shim, driven by this test): an
// answer that belongs to an earlier job under the same id is not taken as this job's.
#include <chrono>
#include <string>

#include <gtest/gtest.h>

#include "modeshaper/sdk/client.h"
#include "scripted_server.h"

namespace {

using namespace std::chrono_literals;
using namespace scripted;
namespace sdk = modeshaper::sdk;

TEST(Answers, AnAnswerToAnEarlierJobUnderTheSameIdIsNotTaken) {
  Script script;
  std::string error;
  const int domain = Domain();
  msb_server* server = Start(&script, "scripted", domain, &error);
  ASSERT_NE(server, nullptr) << error;

  sdk::ClientOptions options;
  options.client_id = "answer-test";
  options.domain = domain;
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
