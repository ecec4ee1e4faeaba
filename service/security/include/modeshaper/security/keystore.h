#pragma once
// The modeshaper keystore: two certificate authorities and the signed documents of the
// secured bus, laid out as SROS2 users know it.
//   KEYSTORE/public/identity_ca.cert.pem, permissions_ca.cert.pem
//   KEYSTORE/private/identity_ca.key.pem, permissions_ca.key.pem         (0600)
//   KEYSTORE/enclaves/governance.xml, governance.p7s
//   KEYSTORE/enclaves/NAME/  one folder per participant (security/enclave.h), self-contained
//                            so that it can be mounted alone (a volume, a Kubernetes secret)
// `modeshaper keystore init|enroll|list` is the command-line face of these functions.
#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "modeshaper/security/enclave.h"

namespace modeshaper::security {

struct InitOptions {
  int ca_days = 3650;        // validity of both CAs
  int domain_min = 0;        // DDS domain ids the governance and grants cover
  int domain_max = 232;
  bool force = false;        // replace an existing keystore (otherwise an error)
};

struct EnrollOptions {
  Role role = Role::kClient;
  int days = 365;            // validity of the certificate and of the grant
  // For tests of refused participants: an explicit validity window instead of now + days.
  std::optional<std::chrono::system_clock::time_point> not_before, not_after;
  bool force = false;        // replace an existing enclave of that name
};

// Creates the keystore in `dir`: both CAs (ECDSA P-256, SHA-256) and the signed governance
// document (security/governance defaults: unauthenticated participants cannot join, join
// access control on; discovery, liveliness and RTPS messages encrypted; every modeshaper/*
// topic's data encrypted, with read and write access control). False with *why on failure
// (an existing keystore without force, a folder that cannot be written, ...).
bool InitKeystore(const std::string& dir, const InitOptions& options, std::string* why);

// Issues enclave `name` in `dir`/enclaves/NAME: its key and identity certificate, and its
// signed permissions document (the grant of options.role), plus copies of the CA certificates
// and the governance document. Keys are written mode 0600.
bool Enroll(const std::string& dir, const std::string& name, const EnrollOptions& options, std::string* why);

struct EnclaveListing {
  std::string name;
  std::string role;          // from the grant; "?" when it cannot be read
  std::string subject;
  std::string not_after;     // "YYYY-MM-DD HH:MM:SS UTC"
  std::string problem;       // empty, or why LoadEnclave refuses it (expired, ...)
};
// The enclaves of the keystore in `dir`, sorted by name.
bool ListEnclaves(const std::string& dir, std::vector<EnclaveListing>* out, std::string* why);

// The governance and permissions documents (XML) for the keystore's defaults, before signing.
std::string GovernanceXml(const InitOptions& options);
std::string PermissionsXml(const std::string& subject, Role role, const std::string& enclave_name,
                           std::chrono::system_clock::time_point not_before,
                           std::chrono::system_clock::time_point not_after, int domain_min, int domain_max);

}  // namespace modeshaper::security
