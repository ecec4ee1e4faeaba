#pragma once
// `modeshaper summary RESULT.json`: the brief report of a result, for people.
#include <string>
#include <vector>

namespace modeshaper::cli {

int Summary(const std::vector<std::string>& args);

}  // namespace modeshaper::cli
