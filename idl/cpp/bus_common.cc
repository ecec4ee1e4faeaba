#include "bus_common.h"

#include <cstdlib>
#include <cstring>
#include <mutex>
#include <random>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "modeshaper_busTypeObject.h"

namespace modeshaper::bus {
namespace fdds = eprosima::fastdds::dds;

bool LoadProfiles(const std::string& path, std::string* why) {
  static std::mutex mu;
  static bool loaded = false;
  std::lock_guard<std::mutex> lock(mu);
  if (loaded) return true;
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

int ResolveDomain(int domain) {
  if (domain >= 0) return domain;
  if (const char* env = std::getenv(kDomainEnv); env != nullptr && *env != '\0') {
    char* end = nullptr;
    const long v = std::strtol(env, &end, 10);
    if (end != env && *end == '\0' && v >= 0 && v <= 232) return static_cast<int>(v);
  }
  return 0;
}

fdds::DomainParticipant* CreateParticipant(int domain, const std::string& name, std::string* why) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos;
  if (factory->get_participant_qos_from_profile(kParticipantProfile, qos) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    *why = std::string("Fast DDS profile '") + kParticipantProfile + "' is missing";
    return nullptr;
  }
  qos.name(name);
  fdds::DomainParticipant* p = factory->create_participant(static_cast<fdds::DomainId_t>(domain), qos);
  if (p == nullptr) *why = "cannot create a DDS participant on domain " + std::to_string(domain);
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
