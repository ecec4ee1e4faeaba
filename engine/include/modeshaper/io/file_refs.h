#pragma once
// File references in a job, resolved on the client side before the job is validated, run or
// submitted (the engine and the service never read files: a job on the bus is self-contained).
//
//   {"csv_file": "markers.csv", ...}   ->  {"csv": "<text of the file>", ...}
//   {"json_file": "contacts.json"}     ->  the parsed content of the file
//
// A relative path is taken from `base_dir` (the directory of the job file); references inside an
// included JSON file are taken from that file's directory. Used by the inverse_dynamics kind's
// marker, force-plate and contact-template inputs, but resolved wherever they appear.
#include <filesystem>

#include "modeshaper/io/reader.h"

namespace modeshaper {

// Throws JobError(kInvalidSpec) naming the "csv_file"/"json_file" field when a reference is not
// a string, the file cannot be read, a JSON file does not parse, or includes nest too deeply.
void ResolveFileReferences(Json& job, const std::filesystem::path& base_dir);

}  // namespace modeshaper
