#include "bus_common.h"

#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <random>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/topic/IContentFilter.hpp>
#include <fastdds/dds/topic/IContentFilterFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/log/StdoutErrConsumer.hpp>

#include "modeshaper_busTypeObject.h"

namespace modeshaper::bus {
namespace fdds = eprosima::fastdds::dds;

bool LoadProfiles(const std::string& path, std::string* why) {
  static std::mutex mu;
  static bool loaded = false;
  std::lock_guard<std::mutex> lock(mu);
  if (loaded) return true;
  if (!ApplyDdsLogLevel(std::getenv(kDdsLogEnv), why)) return false;
  // The TypeObjects let Fast DDS evaluate content filters on our types' fields.
  registermodeshaper_busTypes();
  std::string file = path;
  if (file.empty()) {
    if (const char* env = std::getenv(kProfilesEnv); env != nullptr && *env != '\0') file = env;
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  eprosima::fastrtps::types::ReturnCode_t rc;
  if (file.empty()) {
    const char* xml = EmbeddedProfilesXml();
    rc = factory->load_XML_profiles_string(xml, std::strlen(xml));
  } else {
    rc = factory->load_XML_profiles_file(file);
  }
  if (rc != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    *why = file.empty() ? "the embedded Fast DDS profiles do not load"
                        : "cannot load Fast DDS profiles from " + file;
    return false;
  }
  loaded = true;
  return true;
}

bool ApplyDdsLogLevel(const char* level, std::string* why) {
  if (level == nullptr || *level == '\0') return true;
  const std::string v = level;
  fdds::Log::Kind kind;
  if (v == "error") {
    kind = fdds::Log::Kind::Error;
  } else if (v == "warning") {
    kind = fdds::Log::Kind::Warning;
  } else if (v == "info") {
    kind = fdds::Log::Kind::Info;
  } else {
    *why = std::string(kDdsLogEnv) + " must be error, warning or info, not '" + v + "'";
    return false;
  }
  // Every message to stderr: Fast DDS' default consumer writes those less severe than an
  // error to stdout, which carries the CLI's JSON.
  auto consumer = std::make_unique<fdds::StdoutErrConsumer>();
  consumer->stderr_threshold(fdds::Log::Kind::Info);
  fdds::Log::ClearConsumers();
  fdds::Log::RegisterConsumer(std::move(consumer));
  fdds::Log::SetVerbosity(kind);
  return true;
}

int ResolveDomain(int domain) {
  if (domain >= 0) return domain;
  if (const char* env = std::getenv(kDomainEnv); env != nullptr && *env != '\0') {
    char* end = nullptr;
    const long v = std::strtol(env, &end, 10);
    if (end != env && *end == '\0' && v >= 0 && v <= 232) return static_cast<int>(v);
  }
  return 0;
}

bool ClientIdMatches(const unsigned char* data, std::size_t length, const std::string& client_id) {
  // Encapsulation: {0x00, 0x00} CDR big endian, {0x00, 0x01} little endian; then the body,
  // alignment relative to its start: octet[16] job_id, string server_id, string client_id.
  if (length < 4 || data[0] != 0 || data[1] > 1) return true;
  const bool little = data[1] == 1;
  const unsigned char* body = data + 4;
  const std::size_t size = length - 4;
  std::size_t at = 16;
  auto read_string = [&](const unsigned char** text, std::uint32_t* n) {
    at = (at + 3) & ~std::size_t{3};
    if (at + 4 > size) return false;
    const unsigned char* b = body + at;
    *n = little ? (b[0] | b[1] << 8 | b[2] << 16 | std::uint32_t{b[3]} << 24)
                : (std::uint32_t{b[0]} << 24 | b[1] << 16 | b[2] << 8 | b[3]);
    at += 4;
    if (*n == 0 || at + *n > size) return false;  // CDR strings carry their NUL
    *text = body + at;
    at += *n;
    return true;
  };
  const unsigned char* text = nullptr;
  std::uint32_t n = 0;
  if (!read_string(&text, &n)) return true;  // server_id
  if (!read_string(&text, &n)) return true;  // client_id
  return n - 1 == client_id.size() && std::memcmp(text, client_id.data(), client_id.size()) == 0;
}

namespace {

// Fast DDS' filter interfaces have public non-virtual destructors; these classes are never
// deleted through them (delete_content_filter casts back first).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"

// "client_id = %0" with %0 an SQL literal ('...', '' for a quote inside).
class ClientIdFilter final : public fdds::IContentFilter {
 public:
  std::string client_id;
  bool evaluate(const SerializedPayload& payload, const FilterSampleInfo&, const GUID_t&) const override {
    return ClientIdMatches(payload.data, payload.length, client_id);
  }
};

bool UnquoteSql(const std::string& literal, std::string* out) {
  if (literal.size() < 2 || literal.front() != '\'' || literal.back() != '\'') return false;
  out->clear();
  for (std::size_t i = 1; i + 1 < literal.size(); ++i) {
    if (literal[i] == '\'') {
      if (i + 2 >= literal.size() || literal[i + 1] != '\'') return false;
      ++i;
    }
    out->push_back(literal[i]);
  }
  return true;
}

class ClientIdFilterFactory final : public fdds::IContentFilterFactory {
 public:
  ReturnCode_t create_content_filter(const char*, const char*, const fdds::TopicDataType*, const char* expression,
                                     const ParameterSeq& parameters, fdds::IContentFilter*& instance) override {
    // Called with a null expression when only the parameters changed.
    if (expression != nullptr && std::string(expression) != "client_id = %0") return ReturnCode_t::RETCODE_BAD_PARAMETER;
    if (parameters.length() != 1) return ReturnCode_t::RETCODE_BAD_PARAMETER;
    std::string id;
    if (!UnquoteSql(parameters[0], &id)) return ReturnCode_t::RETCODE_BAD_PARAMETER;
    auto* filter = instance != nullptr ? static_cast<ClientIdFilter*>(instance) : new ClientIdFilter;
    filter->client_id = id;
    instance = filter;
    return ReturnCode_t::RETCODE_OK;
  }
  ReturnCode_t delete_content_filter(const char*, fdds::IContentFilter* instance) override {
    delete static_cast<ClientIdFilter*>(instance);
    return ReturnCode_t::RETCODE_OK;
  }
};

#pragma GCC diagnostic pop

ClientIdFilterFactory g_client_filter_factory;

}  // namespace

fdds::DomainParticipant* CreateParticipant(int domain, const std::string& name, std::string* why) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(kParticipantProfile, qos) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    *why = std::string("Fast DDS profile '") + kParticipantProfile + "' is missing";
    return nullptr;
  }
  qos.name(name);
  fdds::DomainParticipant* p = factory->create_participant(static_cast<fdds::DomainId_t>(domain), qos);
  if (p == nullptr) {
    *why = "cannot create a DDS participant on domain " + std::to_string(domain);
    return nullptr;
  }
  p->register_content_filter_factory(kClientFilterClass, &g_client_filter_factory);
  return p;
}

fdds::TypeSupport RegisterType(fdds::DomainParticipant* participant, fdds::TopicDataType* type) {
  type->auto_fill_type_information(false);
  type->auto_fill_type_object(false);
  fdds::TypeSupport ts(type);
  ts.register_type(participant);
  return ts;
}

void DeleteParticipant(fdds::DomainParticipant* participant) {
  if (participant == nullptr) return;
  participant->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
}

std::string JobIdHex(const JobIdBytes& id) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s(32, '0');
  for (std::size_t i = 0; i < id.size(); ++i) {
    s[2 * i] = kDigits[id[i] >> 4];
    s[2 * i + 1] = kDigits[id[i] & 0xF];
  }
  return s;
}

bool ParseJobId(const std::string& text, JobIdBytes* id) {
  std::string hex;
  for (char c : text) {
    if (c == '-') continue;
    hex.push_back(c);
  }
  if (hex.size() != 32) return false;
  auto nibble = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
  };
  for (std::size_t i = 0; i < 16; ++i) {
    const int hi = nibble(hex[2 * i]), lo = nibble(hex[2 * i + 1]);
    if (hi < 0 || lo < 0) return false;
    (*id)[i] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  return true;
}

JobIdBytes RandomJobId() {
  static std::mutex mu;
  static std::mt19937_64 gen{std::random_device{}()};
  std::lock_guard<std::mutex> lock(mu);
  JobIdBytes id{};
  for (std::size_t i = 0; i < id.size(); i += 8) {
    const std::uint64_t v = gen();
    std::memcpy(id.data() + i, &v, 8);
  }
  return id;
}

std::string SqlLiteral(const std::string& value) {
  std::string out = "'";
  for (char c : value) {
    if (c == '\'') out += "''";
    else out.push_back(c);
  }
  return out + "'";
}

}  // namespace modeshaper::bus
