#include "modeshaper/job.h"

#include <atomic>
#include <numbers>

#include <gtest/gtest.h>
#include <openssl/evp.h>

#include <cstdio>

#include "modeshaper/version.h"
#include "test_util.h"

namespace modeshaper {
namespace {

Json SmallJob() {
  return {{"kind", "specify"},
          {"spec", {{"period", 2.0}, {"trajectories", {{{"waveform", "sine"}}, {{"waveform", "sine"}, {"phase", 1.0}}}}}}};
}

TEST(Job, ResultCarriesVersionHashAndTiming) {
  const Json out = RunJob(SmallJob());
  ASSERT_EQ(out["status"], "ok") << out.dump(2);
  EXPECT_EQ(out["engine_version"], MODESHAPER_VERSION);
  EXPECT_EQ(out["kind"], "specify");
  EXPECT_EQ(out["job_hash"].get<std::string>().rfind("sha256:", 0), 0u);
  EXPECT_GE(out["wall_time_s"].get<double>(), 0.0);
}

TEST(Job, HashDependsOnTheSpecNotOnKeyOrder) {
  Json a = SmallJob();
  Json b = Json::parse(R"({"spec": {"trajectories": [{"waveform": "sine"}, {"phase": 1.0, "waveform": "sine"}], "period": 2.0}, "kind": "specify"})");
  EXPECT_EQ(JobHash(a), JobHash(b));
  b["spec"]["period"] = 2.5;
  EXPECT_NE(JobHash(a), JobHash(b));
}

// The hash as it was computed before it moved to job_hash.cc (a copied canonical object,
// dumped, hashed by the implicit SHA-256 fetch): stored jobs and clients' expectations depend
// on the values staying the same.
std::string ReferenceHash(const Json& job) {
  Json canonical = {{"kind", job.value("kind", Json())},
                    {"spec", job.value("spec", Json())},
                    {"options", job.value("options", Json::object())}};
  const std::string text = canonical.dump();
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_Digest(text.data(), text.size(), digest, &len, EVP_sha256(), nullptr);
  std::string hex = "sha256:";
  char two[3];
  for (unsigned int i = 0; i < len; ++i) {
    std::snprintf(two, sizeof two, "%02x", digest[i]);
    hex += two;
  }
  return hex;
}

TEST(Job, HashKeepsItsValues) {
  const char* docs[] = {
      R"({"kind":"specify","spec":{"period":2.0}})",
      R"({"spec":{"period":2.0},"kind":"specify","options":{"seed":7,"threads":2}})",
      R"({"kind":"simulate"})",
      R"({"spec":[1,2.5e-300,-0.0,1e300,12345678901234567890]})",
      R"({})",
      R"({"kind":null,"options":null,"spec":null,"id":"x","label":"y"})",
      R"({"kind":"specify","spec":{"name":"caf\u00e9 \ud83d\ude00 \"q\" \\ \n","z":{},"a":[]}})",
      R"({"kind":3,"spec":{"b":{"d":1,"c":2},"a":true}})",
  };
  for (const char* d : docs) EXPECT_EQ(JobHash(Json::parse(d)), ReferenceHash(Json::parse(d))) << d;
  // Against a digest from outside this code: printf '%s' '{"kind":"specify","options":{},"spec":{"period":2.0}}' | sha256sum
  EXPECT_EQ(JobHash(Json::parse(R"({"spec":{"period":2.0},"kind":"specify"})")),
            "sha256:d50178b3640d78d2b973fc52bf16efc5b6ea4422a5d5314b754dc72dabd02a9e");
  EXPECT_THROW(JobHash(Json::array()), std::invalid_argument);
}

TEST(Job, SameJobGivesTheSameResult) {
  Json a = RunJob(SmallJob()), b = RunJob(SmallJob());
  a.erase("wall_time_s");
  b.erase("wall_time_s");
  EXPECT_EQ(a, b);
}

TEST(Job, UnknownKindAndFieldsAreTypedErrors) {
  testing::ExpectError(RunJob({{"kind", "levitate"}, {"spec", Json::object()}}), "unknown_kind", "/kind");
  Json j = SmallJob();
  j["optoins"] = Json::object();
  testing::ExpectError(RunJob(j), "invalid_spec", "/optoins");
  j = SmallJob();
  j["options"] = {{"threads", 0}};
  testing::ExpectError(RunJob(j), "invalid_spec", "/options/threads");
  testing::ExpectError(RunJob(Json::array()), "invalid_spec", "");
  testing::ExpectError(RunJob({{"spec", Json::object()}}), "invalid_spec", "/kind");
}

TEST(Job, InvalidJsonTextIsATypedError) {
  const Json out = RunJobText("{\"kind\": ");
  EXPECT_EQ(out["error"]["code"], "invalid_json");
}

// JSON has no NaN or Inf: such literals in job text are invalid JSON, and the message says where.
TEST(Job, NonFiniteLiteralsInJobTextAreInvalidJsonWithTheirPosition) {
  for (const char* literal : {"NaN", "Infinity", "1e999"}) {
    const std::string text = std::string("{\"kind\": \"specify\",\n \"spec\": {\"period\": ") + literal + "}}";
    for (const Json& out : {RunJobText(text), ValidateJobText(text)}) {
      EXPECT_EQ(out["status"], "error") << literal;
      EXPECT_EQ(out["error"]["code"], "invalid_json") << literal;
      const std::string message = out["error"]["message"];
      // Where: line and column, or for an overflowing number the literal itself.
      EXPECT_TRUE(message.find("line 2") != std::string::npos || message.find(literal) != std::string::npos) << message;
    }
  }
}

TEST(Job, RaisedCancelFlagStopsTheJob) {
  std::atomic<int> cancel{1};
  Json j = SmallJob();
  j["spec"]["simulate"] = {{"duration", 100.0}, {"sample_rate", 100.0}};
  const Json out = RunJob(j, {}, &cancel);
  EXPECT_EQ(out["error"]["code"], "cancelled");
}

TEST(Job, ValidateDoesNotRunNumerics) {
  Json j = SmallJob();
  j["spec"]["simulate"] = {{"duration", 1e6}, {"sample_rate", 1.0}};
  EXPECT_EQ(ValidateJob(j)["status"], "valid");
  j["spec"]["simulate"]["sample_rate"] = -1;
  testing::ExpectError(ValidateJob(j), "invalid_spec", "/spec/simulate/sample_rate");
}

TEST(Job, ProgressReachesOneOnSuccess) {
  double last = -1;
  RunJob(SmallJob(), [&](double f, std::string_view) { last = f; });
  EXPECT_EQ(last, 1.0);
}

}  // namespace
}  // namespace modeshaper
