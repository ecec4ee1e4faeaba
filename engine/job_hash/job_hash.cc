#include "modeshaper/job_hash.h"

#include <openssl/evp.h>

#include <stdexcept>
#include <string>

namespace modeshaper {

namespace {

// The text `{"kind":K,"options":O,"spec":S}` is what dumping that object gives (nlohmann
// sorts keys; "kind" < "options" < "spec"), written without copying the three values.
void AppendMember(std::string* out, const char* key, const nlohmann::json* value, const char* absent) {
  out->append(key);
  if (value == nullptr) {
    out->append(absent);
  } else {
    out->append(value->dump());
  }
}

const nlohmann::json* Member(const nlohmann::json& job, const char* key) {
  const auto it = job.find(key);
  return it == job.end() ? nullptr : &*it;
}

}  // namespace

std::string JobHash(const nlohmann::json& job) {
  if (!job.is_object()) throw std::invalid_argument("JobHash: the job is not a JSON object");
  std::string text = "{";
  AppendMember(&text, "\"kind\":", Member(job, "kind"), "null");
  AppendMember(&text, ",\"options\":", Member(job, "options"), "{}");
  AppendMember(&text, ",\"spec\":", Member(job, "spec"), "null");
  text.push_back('}');
  // Fetched once (an implicit fetch per call costs OpenSSL 3 a provider lookup).
  static EVP_MD* const sha256 = EVP_MD_fetch(nullptr, "SHA256", nullptr);
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  if (sha256 == nullptr || EVP_Digest(text.data(), text.size(), digest, &len, sha256, nullptr) != 1)
    throw std::runtime_error("JobHash: SHA-256 is not available");
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out = "sha256:";
  out.reserve(out.size() + 2 * len);
  for (unsigned int i = 0; i < len; ++i) {
    out.push_back(kHex[digest[i] >> 4]);
    out.push_back(kHex[digest[i] & 15]);
  }
  return out;
}

}  // namespace modeshaper
