#pragma once
// The CLI's commands that talk to design servers and plants over DDS (issue 6).
#include <string>
#include <vector>

namespace modeshaper::cli {

void RemoteUsage();
// Returns -1 when `cmd` is not a remote command.
int RunRemote(const std::string& cmd, const std::vector<std::string>& args);

}  // namespace modeshaper::cli
