// SDK pieces that need no DDS peer (answer_test.cc has one).
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "modeshaper/job_hash.h"
#include "modeshaper/sdk/client.h"

namespace {

// What Submit read before the SAX pass: the kind from a whole DOM parse.
std::string KindFromDom(const std::string& text) {
  const nlohmann::json parsed = nlohmann::json::parse(text, nullptr, false);
  if (!parsed.is_discarded() && parsed.is_object() && parsed.contains("kind") && parsed["kind"].is_string()) {
    return parsed["kind"].get<std::string>();
  }
  return "";
}

TEST(TopLevelKind, ReadsTheKindAsTheWholeDocumentParseDid) {
  const char* docs[] = {
      R"({"kind":"simulate","spec":{"system":{"a":{"rows":2,"cols":2,"data":[0.0,1.0,-1.0,-0.1]}}}})",
      R"({"spec":{"kind":"nested","x":[{"kind":"deeper"}]},"kind":"specify","options":{"seed":1}})",
      R"({"spec":{"kind":"nested only"}})",
      R"({"kind":5})",
      R"({"kind":null})",
      R"({"kind":{"name":"simulate"}})",
      R"({"kind":["simulate"]})",
      R"({"kind":"a","kind":"b"})",
      R"({"kind":"a","kind":7})",
      R"({"kind":"caf\u00e9 \"q\""})",
      R"(  { "kind" : "spaced" }  )",
      R"(["kind","simulate"])",
      R"("simulate")",
      R"({"kind":"simulate"} trailing)",
      R"({"kind":"simulate")",
      "",
      "{}",
  };
  for (const char* d : docs) EXPECT_EQ(modeshaper::sdk::TopLevelKind(d), KindFromDom(d)) << d;
  EXPECT_EQ(modeshaper::sdk::TopLevelKind(R"({"spec":{},"kind":"specify"})"), "specify");
}

}  // namespace

namespace {

// Engine-shaped result documents (the engine writes its keys sorted).
std::string Envelope(const std::string& hash, const std::string& rest = R"("kind":"simulate","status":"ok")") {
  return R"({"engine_version":"0.1.0",)" + (hash.empty() ? "" : R"("job_hash":")" + hash + R"(",)") + rest + "}";
}

}  // namespace

TEST(AnswerJobHash, ReadsTheTopLevelHashOnly) {
  EXPECT_EQ(modeshaper::sdk::AnswerJobHash(Envelope("sha256:ab")), "sha256:ab");
  EXPECT_EQ(modeshaper::sdk::AnswerJobHash(
                R"({"engine_version":"0.1.0","error":{"code":"invalid_spec","message":"\"job_hash\":\"x\"","path":""},"job_hash":"sha256:cd","status":"error"})"),
            "sha256:cd");
  // Nested, absent, not a string, not an object, not JSON, empty (the server's own answers).
  EXPECT_EQ(modeshaper::sdk::AnswerJobHash(R"({"result":{"job_hash":"sha256:ef"}})"), "");
  EXPECT_EQ(modeshaper::sdk::AnswerJobHash(Envelope("")), "");
  EXPECT_EQ(modeshaper::sdk::AnswerJobHash(R"({"job_hash":7})"), "");
  EXPECT_EQ(modeshaper::sdk::AnswerJobHash(R"([{"job_hash":"sha256:ab"}])"), "");
  EXPECT_EQ(modeshaper::sdk::AnswerJobHash("{not json"), "");
  EXPECT_EQ(modeshaper::sdk::AnswerJobHash(""), "");
}

TEST(ExpectedJobHash, IsTheEnginesHashOfTheJobText) {
  // Same job in other whitespace and key order: same hash; another spec: another.
  const std::string a = R"({"kind":"simulate","spec":{"duration":1.0,"sample_rate":10.0}})";
  const std::string b = "{ \"spec\" : {\"sample_rate\":10.0, \"duration\":1.0},\n \"kind\":\"simulate\", \"options\":{} }";
  const std::string c = R"({"kind":"simulate","spec":{"duration":2.0,"sample_rate":10.0}})";
  EXPECT_EQ(modeshaper::sdk::ExpectedJobHash(a), modeshaper::JobHash(nlohmann::json::parse(a)));
  EXPECT_EQ(modeshaper::sdk::ExpectedJobHash(a), modeshaper::sdk::ExpectedJobHash(b));
  EXPECT_NE(modeshaper::sdk::ExpectedJobHash(a), modeshaper::sdk::ExpectedJobHash(c));
  EXPECT_EQ(modeshaper::sdk::ExpectedJobHash("[1]"), "");
  EXPECT_EQ(modeshaper::sdk::ExpectedJobHash("{oops"), "");
}
