// Runs a small specify job through the installed C++ library and checks the result.
#include <iostream>

#include "modeshaper/job.h"

int main() {
  const modeshaper::Json job = {
      {"kind", "specify"},
      {"spec", {{"period", 2.0}, {"trajectories", {{{"waveform", "sine"}}, {{"waveform", "sine"}, {"phase", 1.0}}}}}}};
  const modeshaper::Json out = modeshaper::RunJob(job);
  const bool ok = out["status"] == "ok" && out["result"]["checks"]["eigenvalue_relative_error"].get<double>() < 1e-9;
  std::cout << (ok ? "consumer: ok" : "consumer: FAILED " + out.dump()) << "\n";
  return ok ? 0 : 1;
}
