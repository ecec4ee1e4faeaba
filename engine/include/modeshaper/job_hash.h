#pragma once
// The engine's job hash, shared with the client SDK (which checks that an answer is the one
// to the job it sent, not an earlier job's under the same id).
#include <string>

#include <nlohmann/json.hpp>

namespace modeshaper {

// "sha256:" + hex SHA-256 of the canonical text of the job's kind, spec and options: the
// compact, sorted-key dump of {"kind": ..., "options": ... ({} when absent), "spec": ...}
// (absent kind or spec: null). `job` must be an object.
std::string JobHash(const nlohmann::json& job);

}  // namespace modeshaper
