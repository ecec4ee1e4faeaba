#include "report_command.h"

#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>

namespace modeshaper::cli {
namespace {
constexpr const char* kPython = "/usr/bin/python3";  // Debian's, with python3-matplotlib
}

std::string ReportTool(const char* argv0) {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("MODESHAPER_REPORT_TOOL"); env != nullptr && *env != '\0') return env;
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) self = fs::absolute(argv0, ec);
  const fs::path installed = self.parent_path() / ".." / "libexec" / "modeshaper" / "modeshaper-report";
  if (fs::exists(installed, ec)) return installed.lexically_normal().string();
  const fs::path source = MODESHAPER_REPORT_SOURCE_TOOL;
  if (fs::exists(source, ec)) return source.string();
  return {};
}

int Report(const std::vector<std::string>& args, const char* argv0) {
  const std::string tool = ReportTool(argv0);
  if (tool.empty()) {
    std::cerr << "modeshaper: the report tool is not installed (set MODESHAPER_REPORT_TOOL)\n";
    return 2;
  }
  std::vector<std::string> storage = {"python3", tool};
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : storage) argv.push_back(s.data());
  argv.push_back(nullptr);
  execv(kPython, argv.data());
  std::cerr << "modeshaper: cannot run " << kPython << ": " << std::strerror(errno) << "\n";
  return 2;
}

}  // namespace modeshaper::cli
