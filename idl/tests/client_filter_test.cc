// The SDK's client_id content filter (bus_common.h, kClientFilterClass) reads client_id straight
// from the CDR payload: checked here against samples serialized by the generated type support,
// in both byte orders' worth of string lengths and with the payloads a writer really produces.
#include <string>

#include <fastdds/dds/log/Log.hpp>
#include <fastdds/rtps/common/SerializedPayload.h>
#include <gtest/gtest.h>

#include "bus_common.h"
#include "modeshaper_busPubSubTypes.h"

namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;
using modeshaper::bus::ClientIdMatches;

template <class PubSub, class Sample>
SerializedPayload_t Serialize(Sample& sample) {
  PubSub type;
  SerializedPayload_t payload(type.getSerializedSizeProvider(&sample)());
  EXPECT_TRUE(type.serialize(&sample, &payload));
  return payload;
}

TEST(ClientIdFilter, MatchesTheStatusOfItsOwnClientOnly) {
  for (const std::string server : {"", "s", "s1", "srv", "a-longer-server-id"}) {
    modeshaper::bus::JobStatus s;
    s.job_id().fill(7);
    s.server_id(server);
    s.client_id("client-42");
    s.stage("running");
    const SerializedPayload_t p = Serialize<modeshaper::bus::JobStatusPubSubType>(s);
    EXPECT_TRUE(ClientIdMatches(p.data, p.length, "client-42")) << server;
    EXPECT_FALSE(ClientIdMatches(p.data, p.length, "client-4")) << server;
    EXPECT_FALSE(ClientIdMatches(p.data, p.length, "client-421")) << server;
    EXPECT_FALSE(ClientIdMatches(p.data, p.length, "")) << server;
  }
}

TEST(ClientIdFilter, MatchesResultsAndEmptyClientIds) {
  modeshaper::bus::JobResult r;
  r.server_id("s1");
  r.client_id("");
  r.result_json(std::string(5000, 'x'));
  const SerializedPayload_t p = Serialize<modeshaper::bus::JobResultPubSubType>(r);
  EXPECT_TRUE(ClientIdMatches(p.data, p.length, ""));
  EXPECT_FALSE(ClientIdMatches(p.data, p.length, "c"));
}

TEST(ClientIdFilter, LetsUndecodablePayloadsThrough) {
  const unsigned char short_payload[3] = {0, 1, 0};
  EXPECT_TRUE(ClientIdMatches(short_payload, sizeof short_payload, "c"));
  unsigned char truncated[24] = {0, 1, 0, 0};  // header, job id, then a length past the end
  truncated[20] = 200;
  EXPECT_TRUE(ClientIdMatches(truncated, sizeof truncated, "c"));
}

// The server's bus retention unregisters finished jobs' status and result instances; Fast DDS
// 2.9.1 applies content filters to those key-only samples (eProsima/Fast-DDS#4876): a writer
// evaluates them on an empty payload, a reader on what arrived (at most the key). They must
// pass, so that every reader frees its instance entry, and never be read past their end.
TEST(ClientIdFilter, LetsKeyOnlyUnregisterSamplesThrough) {
  EXPECT_TRUE(ClientIdMatches(nullptr, 0, "c"));
  unsigned char key_only[20] = {0, 1, 0, 0};  // header and the 16-byte job id, nothing more
  for (int i = 4; i < 20; ++i) key_only[i] = static_cast<unsigned char>(0x40 + i);
  EXPECT_TRUE(ClientIdMatches(key_only, sizeof key_only, "c"));
  EXPECT_TRUE(ClientIdMatches(key_only, sizeof key_only, ""));
}

}  // namespace

namespace {

TEST(DdsLogLevel, TakesTheThreeLevelsAndNamesTheVariableOtherwise) {
  namespace fdds = eprosima::fastdds::dds;
  std::string why;
  EXPECT_TRUE(modeshaper::bus::ApplyDdsLogLevel(nullptr, &why));
  EXPECT_TRUE(modeshaper::bus::ApplyDdsLogLevel("", &why));
  EXPECT_TRUE(modeshaper::bus::ApplyDdsLogLevel("warning", &why));
  EXPECT_EQ(fdds::Log::GetVerbosity(), fdds::Log::Kind::Warning);
  EXPECT_TRUE(modeshaper::bus::ApplyDdsLogLevel("info", &why));
  EXPECT_EQ(fdds::Log::GetVerbosity(), fdds::Log::Kind::Info);
  for (const char* bad : {"Warning", "warn", "debug", "error "}) {
    why.clear();
    EXPECT_FALSE(modeshaper::bus::ApplyDdsLogLevel(bad, &why)) << bad;
    EXPECT_NE(why.find("MODESHAPER_DDS_LOG"), std::string::npos) << why;
    EXPECT_NE(why.find(std::string("'") + bad + "'"), std::string::npos) << why;
    EXPECT_EQ(fdds::Log::GetVerbosity(), fdds::Log::Kind::Info) << "a bad value changes nothing";
  }
  EXPECT_TRUE(modeshaper::bus::ApplyDdsLogLevel("error", &why));
  EXPECT_EQ(fdds::Log::GetVerbosity(), fdds::Log::Kind::Error);
}

TEST(DdsLogLevel, WarningsGoToStderrNotStdout) {
  // stdout carries the CLI's JSON; Fast DDS' default consumer would print warnings there.
  namespace fdds = eprosima::fastdds::dds;
  std::string why;
  ASSERT_TRUE(modeshaper::bus::ApplyDdsLogLevel("warning", &why));
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  EPROSIMA_LOG_WARNING(MODESHAPER_TEST, "a warning for the log test");
  fdds::Log::Flush();
  const std::string out = testing::internal::GetCapturedStdout();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(out.find("a warning for the log test"), std::string::npos) << out;
  EXPECT_NE(err.find("a warning for the log test"), std::string::npos) << err;
  ASSERT_TRUE(modeshaper::bus::ApplyDdsLogLevel("error", &why));
}

}  // namespace
