#include "summary.h"

#include <fstream>
#include <iostream>
#include <iterator>

#include "modeshaper/job.h"

namespace modeshaper::cli {

int Summary(const std::vector<std::string>& args) {
  if (args.size() != 1) {
    std::cerr << "usage: modeshaper summary RESULT.json|-\n";
    return 2;
  }
  std::string text;
  if (args[0] == "-") {
    text.assign(std::istreambuf_iterator<char>(std::cin), {});
  } else {
    std::ifstream in(args[0], std::ios::binary);
    if (!in) {
      std::cerr << "modeshaper: cannot read " << args[0] << "\n";
      return 2;
    }
    text.assign(std::istreambuf_iterator<char>(in), {});
  }
  const Json r = Json::parse(text, nullptr, false);
  if (r.is_discarded() || !r.is_object() || !r.contains("status")) {
    std::cerr << "modeshaper: " << args[0] << " is not a modeshaper result\n";
    return 2;
  }
  std::cout << r.value("kind", std::string("?")) << ": " << r.value("status", std::string("?"));
  if (r.contains("wall_time_s")) std::cout << " in " << r["wall_time_s"].get<double>() << " s";
  std::cout << " (engine " << r.value("engine_version", std::string("?")) << ", "
            << r.value("job_hash", std::string("no hash")) << ")\n";
  if (r.value("status", "") == "error") {
    const Json& e = r["error"];
    std::cout << "  error " << e.value("code", "") << " at '" << e.value("path", "") << "': " << e.value("message", "")
              << "\n";
    return 1;
  }
  const Json& res = r["result"];
  if (res.contains("summary")) {
    for (const auto& line : res["summary"]) std::cout << "  " << line.get<std::string>() << "\n";
  }
  return 0;
}

}  // namespace modeshaper::cli
