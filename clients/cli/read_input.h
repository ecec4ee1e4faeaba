#pragma once
// The whole of a file, or of standard input for "-", for the CLI's commands.
#include <string>

#include "modeshaper/io/reader.h"

namespace modeshaper::cli {

bool ReadInput(const std::string& path, std::string* text);

// Resolves the job's file references ("csv_file", "json_file"; modeshaper/io/file_refs.h)
// relative to the job file's directory (the working directory for "-") and rewrites `text`.
// Text that is not JSON is left for the engine to report. On a bad reference returns false with
// the typed error result in `error`.
bool ResolveJobFiles(const std::string& job_path, std::string* text, Json* error);

}  // namespace modeshaper::cli
