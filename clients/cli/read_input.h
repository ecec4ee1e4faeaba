#pragma once
// The whole of a file, or of standard input for "-", for the CLI's commands.
#include <string>

namespace modeshaper::cli {

bool ReadInput(const std::string& path, std::string* text);

}  // namespace modeshaper::cli
