#include "modeshaper/io/file_refs.h"

#include "modeshaper/io/reader.h"

#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>

namespace modeshaper {
namespace {

constexpr int kMaxDepth = 8;
constexpr std::uintmax_t kMaxBytes = std::uintmax_t{1} << 30;

[[noreturn]] void Fail(const std::string& path, const std::string& message) {
  throw JobError(ErrorCode::kInvalidSpec, path, path + ": " + message);
}

std::filesystem::path FileOf(const Json& ref, const std::filesystem::path& base, const std::string& path) {
  if (!ref.is_string() || ref.get<std::string>().empty()) Fail(path, "must be a file name (string)");
  std::filesystem::path p(ref.get<std::string>());
  return p.is_absolute() ? p : base / p;
}

std::string ReadFile(const std::filesystem::path& file, const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) Fail(path, "'" + file.string() + "': no such file");
  const auto size = std::filesystem::file_size(file, ec);
  if (!ec && size > kMaxBytes) {
    throw JobError(ErrorCode::kTooLarge, path, path + ": '" + file.string() + "' is larger than 1 GiB");
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) Fail(path, "'" + file.string() + "': cannot be read");
  return {std::istreambuf_iterator<char>(in), {}};
}

void Resolve(Json& node, const std::filesystem::path& base, const std::string& path, int depth) {
  if (node.is_array()) {
    for (std::size_t i = 0; i < node.size(); ++i) Resolve(node[i], base, path + "/" + std::to_string(i), depth);
    return;
  }
  if (!node.is_object()) return;
  if (node.contains("json_file")) {
    const std::string at = path + "/json_file";
    if (node.size() != 1) Fail(at, "must be the only key of its object (the object is replaced by the file)");
    if (depth >= kMaxDepth) Fail(at, "nests more than " + std::to_string(kMaxDepth) + " includes deep");
    const std::filesystem::path file = FileOf(node["json_file"], base, at);
    Json content = Json::parse(ReadFile(file, at), nullptr, /*allow_exceptions=*/false);
    if (content.is_discarded()) Fail(at, "'" + file.string() + "' is not valid JSON");
    Resolve(content, file.parent_path(), path, depth + 1);
    node = std::move(content);
    return;
  }
  if (node.contains("csv_file")) {
    const std::string at = path + "/csv_file";
    if (node.contains("csv")) Fail(at, "and 'csv' are both given; give one");
    const std::filesystem::path file = FileOf(node["csv_file"], base, at);
    node["csv"] = ReadFile(file, at);
    node.erase("csv_file");
  }
  for (auto& [key, value] : node.items()) Resolve(value, base, path + "/" + EscapePointerToken(key), depth);
}

}  // namespace

void ResolveFileReferences(Json& job, const std::filesystem::path& base_dir) { Resolve(job, base_dir, "", 0); }

}  // namespace modeshaper
