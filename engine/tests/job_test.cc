#include "modeshaper/job.h"

#include <atomic>
#include <numbers>

#include <gtest/gtest.h>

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
