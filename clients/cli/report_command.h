#pragma once
// `modeshaper report RESULT.json --out DIR [--job JOB.json]`: figures and an HTML page, by the
// Python tool in clients/report (Debian's python3-matplotlib).
#include <string>
#include <vector>

namespace modeshaper::cli {

// Replaces the process with the report tool; returns only on failure (exit code 2).
int Report(const std::vector<std::string>& args, const char* argv0);

// The report tool's path: $MODESHAPER_REPORT_TOOL, the installed libexec copy next to this
// executable, or the source tree's copy this binary was built from. Empty when none exists.
std::string ReportTool(const char* argv0);

}  // namespace modeshaper::cli
