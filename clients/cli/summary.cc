#include "summary.h"

#include <fstream>
#include <iostream>
#include <iterator>

#include "modeshaper/job.h"
#include "read_input.h"

namespace modeshaper::cli {
namespace {

// A kind's summary is a list of lines, or an object of figures (printed key: value, nested
// objects indented); anything else is printed as JSON.
void PrintSummary(const Json& s, const std::string& indent) {
  if (s.is_string()) {
    std::cout << indent << s.get<std::string>() << "\n";
  } else if (s.is_array()) {
    for (const auto& line : s) PrintSummary(line, indent);
  } else if (s.is_object()) {
    for (auto it = s.begin(); it != s.end(); ++it) {
      if (it->is_object()) {
        std::cout << indent << it.key() << ":\n";
        PrintSummary(*it, indent + "  ");
      } else {
        std::cout << indent << it.key() << ": " << (it->is_string() ? it->get<std::string>() : it->dump()) << "\n";
      }
    }
  } else {
    std::cout << indent << s.dump() << "\n";
  }
}

}  // namespace

int Summary(const std::vector<std::string>& args) {
  if (args.size() != 1) {
    std::cerr << "usage: modeshaper summary RESULT.json|-\n";
    return 2;
  }
  std::string text;
  if (!ReadInput(args[0], &text)) {
    std::cerr << "modeshaper: cannot read " << args[0] << "\n";
    return 2;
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
  const Json& res = r.value("result", Json::object());
  if (res.contains("summary")) PrintSummary(res["summary"], "  ");
  return 0;
}

}  // namespace modeshaper::cli
