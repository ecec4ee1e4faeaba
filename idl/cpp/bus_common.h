#pragma once
// What every participant on the modeshaper bus shares: topic and profile names, loading the
// Fast DDS XML profiles (a file, else the embedded copy of deploy/fastdds/modeshaper.xml), and
// job-id helpers. The server shim, the plant, the SDK and the benchmarks all build on this.
#include <array>
#include <cstdint>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "modeshaper_bus.h"

namespace modeshaper::bus {

inline constexpr const char* kRequestTopic = "modeshaper/job_request";
inline constexpr const char* kControlTopic = "modeshaper/job_control";
inline constexpr const char* kStatusTopic = "modeshaper/job_status";
inline constexpr const char* kResultTopic = "modeshaper/job_result";
inline constexpr const char* kServerInfoTopic = "modeshaper/server_info";
inline constexpr const char* kPlantStateTopic = "modeshaper/plant_state";
inline constexpr const char* kPlantCommandTopic = "modeshaper/plant_command";

inline constexpr const char* kParticipantProfile = "modeshaper.participant";
inline constexpr const char* kRequestWriterProfile = "modeshaper.request_writer";
inline constexpr const char* kRequestReaderProfile = "modeshaper.request_reader";
inline constexpr const char* kStateWriterProfile = "modeshaper.state_writer";
inline constexpr const char* kStateReaderProfile = "modeshaper.state_reader";
inline constexpr const char* kServerInfoWriterProfile = "modeshaper.server_info_writer";
inline constexpr const char* kServerInfoReaderProfile = "modeshaper.server_info_reader";
inline constexpr const char* kPlantStateWriterProfile = "modeshaper.plant_state_writer";
inline constexpr const char* kPlantStateReaderProfile = "modeshaper.plant_state_reader";
inline constexpr const char* kPlantCommandWriterProfile = "modeshaper.plant_command_writer";
inline constexpr const char* kPlantCommandReaderProfile = "modeshaper.plant_command_reader";

// Environment variable naming a profiles file for every modeshaper process.
inline constexpr const char* kProfilesEnv = "MODESHAPER_DDS_PROFILES";
// Fast DDS' own log verbosity: error (its default), warning or info. Warnings include the
// shared-memory transport's port health checks and port regenerations after a peer died.
inline constexpr const char* kDdsLogEnv = "MODESHAPER_DDS_LOG";
// Environment variable overriding the DDS domain id (default 0).
inline constexpr const char* kDomainEnv = "MODESHAPER_DDS_DOMAIN";

const char* EmbeddedProfilesXml();

// Loads `path` (or $MODESHAPER_DDS_PROFILES when path is empty, else the embedded profiles)
// once per process, and applies $MODESHAPER_DDS_LOG. Returns false and fills *why when the
// file cannot be loaded or the log level is not one of those below.
bool LoadProfiles(const std::string& path, std::string* why);

// Sets Fast DDS' log verbosity from `level` ("error", "warning" or "info"; null or empty:
// left as it is). False and *why naming MODESHAPER_DDS_LOG on any other value.
bool ApplyDdsLogLevel(const char* level, std::string* why);

// The domain id from $MODESHAPER_DDS_DOMAIN when `domain` < 0, else `domain`.
int ResolveDomain(int domain);

// A participant from the modeshaper participant profile; nullptr and *why on failure.
eprosima::fastdds::dds::DomainParticipant* CreateParticipant(int domain, const std::string& name,
                                                             std::string* why);
// The content filter class of the SDK's "only my jobs" filter on job status and result:
// expression "client_id = %0", parameter 0 an SQL string literal. Equivalent to Fast DDS'
// default SQL filter on that expression, but it reads client_id straight from the CDR payload
// instead of building DynamicData per sample (the SQL filter cost ~50-80 us per written sample
// on the server, where writer-side filtering evaluates it, with exceptions thrown inside).
// CreateParticipant registers it on every participant, so servers filter writer-side.
inline constexpr const char* kClientFilterClass = "MODESHAPER_CLIENT_ID";

// Whether the serialized JobStatus / JobResult (both begin job_id, server_id, client_id) in
// `data` (with its 4-byte encapsulation header) names `client_id`. Undecodable payloads pass.
bool ClientIdMatches(const unsigned char* data, std::size_t length, const std::string& client_id);

// Registers `type` with the participant (taking ownership) and returns its TypeSupport.
// Discovery carries no XTypes TypeInformation / TypeObject: Fast DDS 2.9 encodes
// PID_TYPE_INFORMATION in a form Cyclone DDS 0.10 rejects as invalid, and Cyclone then drops
// the whole endpoint announcement (no match at all). Matching falls back to the type name on
// both sides; the @final types have one wire layout. The TypeObjects stay registered locally,
// which is all the SDK's content filters need.
eprosima::fastdds::dds::TypeSupport RegisterType(eprosima::fastdds::dds::DomainParticipant* participant,
                                                 eprosima::fastdds::dds::TopicDataType* type);
// Deletes every entity of the participant, then the participant.
void DeleteParticipant(eprosima::fastdds::dds::DomainParticipant* participant);

using JobIdBytes = std::array<std::uint8_t, 16>;
std::string JobIdHex(const JobIdBytes& id);
// 32 hex digits (dashes allowed, as in a UUID); false on anything else.
bool ParseJobId(const std::string& text, JobIdBytes* id);
JobIdBytes RandomJobId();

// Quotes a string as a DDS-SQL literal for a content-filter parameter.
std::string SqlLiteral(const std::string& value);

}  // namespace modeshaper::bus
