#pragma once
// An enclave: the files one participant of the secured modeshaper bus presents to the OMG DDS
// Security plugins of Fast DDS (PKI-DH authentication, Access-Permissions access control,
// AES-GCM-GMAC cryptography), as `modeshaper keystore enroll` writes them into
// KEYSTORE/enclaves/NAME/ (the SROS2 layout):
//   identity_ca.cert.pem     the identity CA's certificate (who may join)
//   cert.pem, key.pem        this participant's identity certificate and private key (0600)
//   permissions_ca.cert.pem  the permissions CA's certificate (who signs the documents)
//   governance.p7s           the domain's governance document, S/MIME-signed by that CA
//   permissions.p7s          this participant's grant (its role), S/MIME-signed by that CA
// Every process of the bus takes one enclave through MODESHAPER_DDS_SECURITY (or its own
// flag); LoadEnclave checks it before Fast DDS sees it, so that a bad file is reported by name
// at start instead of as a participant that silently matches nobody.
#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace modeshaper::security {

// What a participant may do on the bus; each role is one grant of the permissions document.
//   server    reads job_request, job_control; writes job_status, job_result, server_info
//   client    writes job_request, job_control; reads job_status, job_result, server_info,
//             plant_state
//   plant     reads plant_command; writes plant_state
//   operator  a client that may also write plant_command
//   observer  reads server_info and plant_state only
enum class Role { kServer, kClient, kPlant, kOperator, kObserver };
const char* ToString(Role role);
// False for anything but the five names above.
bool ParseRole(const std::string& text, Role* role);

// The DDS partition holding one client's job traffic. A client (or operator) NAME writes its
// requests and controls and reads its statuses and results only in "modeshaper.client.NAME";
// a server reads and writes every such partition ("modeshaper.client.*"). Other topics stay
// in the default partition.
inline constexpr const char* kClientPartitionPrefix = "modeshaper.client.";
std::string ClientPartition(const std::string& enclave_name);

// Enclave names: 1-64 characters of [a-z0-9._-], starting with a letter or digit (they become
// certificate common names, folder names and partition names).
bool ValidEnclaveName(const std::string& name);

struct Enclave {
  std::string dir;   // absolute path of the enclave folder
  std::string name;  // the enclave's name: its folder name and its certificate's CN
  Role role = Role::kObserver;
  std::string subject;  // the identity certificate's subject, RFC 2253 ("CN=...,OU=...,O=...")
  std::chrono::system_clock::time_point not_before, not_after;  // the certificate's validity
  // Absolute paths of the files above.
  std::string identity_ca, certificate, private_key, permissions_ca, governance, permissions;
};

// Loads and checks the enclave in `dir`: every file present and readable; the certificate
// signed by the identity CA and within its validity now; the private key matching it; the
// governance and permissions documents signed by the permissions CA; the permissions' grant
// naming the certificate's subject, and within its validity. False with *why naming the file
// and what is wrong ("/k/enclaves/alice/cert.pem: expired on 2026-12-01 10:00:00 UTC").
bool LoadEnclave(const std::string& dir, Enclave* enclave, std::string* why);

// The Fast DDS participant properties (dds.sec.*) that make a participant use `enclave`.
std::vector<std::pair<std::string, std::string>> ParticipantProperties(const Enclave& enclave);

}  // namespace modeshaper::security
