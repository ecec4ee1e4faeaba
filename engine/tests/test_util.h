#pragma once
// Helpers shared by the engine's tests.
#include <string>

#include <gtest/gtest.h>

#include "modeshaper/job.h"

namespace modeshaper::testing {

// Runs a job and returns its result JSON.
inline Json Run(const Json& job) { return RunJob(job); }

// Expects a typed error with the given code and JSON pointer.
inline void ExpectError(const Json& result, std::string_view code, std::string_view path) {
  ASSERT_EQ(result.value("status", ""), "error") << result.dump(2);
  EXPECT_EQ(result["error"]["code"], code) << result["error"].dump();
  EXPECT_EQ(result["error"]["path"], path) << result["error"].dump();
  EXPECT_FALSE(result["error"]["message"].get<std::string>().empty());
}

}  // namespace modeshaper::testing
