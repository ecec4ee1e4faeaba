// SDK pieces that need no DDS peer.
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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
