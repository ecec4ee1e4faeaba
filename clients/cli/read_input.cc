#include "read_input.h"

#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>

#include "modeshaper/io/file_refs.h"
#include "modeshaper/job.h"
#include "modeshaper/version.h"

namespace modeshaper::cli {

bool ReadInput(const std::string& path, std::string* text) {
  if (path == "-") {
    text->assign(std::istreambuf_iterator<char>(std::cin), {});
    return true;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  text->assign(std::istreambuf_iterator<char>(in), {});
  return true;
}

bool ResolveJobFiles(const std::string& job_path, std::string* text, Json* error) {
  Json job = Json::parse(*text, nullptr, /*allow_exceptions=*/false);
  if (job.is_discarded()) return true;
  const std::filesystem::path base =
      job_path == "-" ? std::filesystem::path(".") : std::filesystem::path(job_path).parent_path();
  Json resolved = job;
  try {
    ResolveFileReferences(resolved, base.empty() ? std::filesystem::path(".") : base);
  } catch (const JobError& e) {
    *error = {{"engine_version", MODESHAPER_VERSION},
              {"kind", job.is_object() && job.contains("kind") && job["kind"].is_string() ? job["kind"] : Json(nullptr)},
              {"status", "error"},
              {"wall_time_s", 0.0},
              {"error", ErrorJson(e.error())}};
    return false;
  }
  if (resolved != job) *text = resolved.dump();
  return true;
}

}  // namespace modeshaper::cli
