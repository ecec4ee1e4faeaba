// modeshaper: command-line front end of the engine.
//   modeshaper run JOB.json|- [--out FILE] [--compact] [--progress]   run in-process
//   modeshaper validate JOB.json|-                                     check a job, no numerics
//   modeshaper summary RESULT.json|-                                   brief report of a result
//   modeshaper report RESULT.json --out DIR [--job JOB.json]          figures + HTML page
//   modeshaper kinds | version
//   modeshaper submit | status | cancel | servers | watch | plant   over DDS (remote.cc)
// File references in the job ("csv_file", "json_file") are read relative to the job file's
// directory before the job is validated, run or submitted (modeshaper/io/file_refs.h).
// Exit codes: 0 ok, 1 job failed (typed error JSON written), 2 usage or I/O error.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "modeshaper/job.h"
#include "modeshaper/version.h"
#include "read_input.h"
#include "remote.h"
#include "report_command.h"
#include "summary.h"

namespace {

constexpr int kOk = 0, kJobFailed = 1, kUsage = 2;

void Usage() {
  std::cerr << "usage: modeshaper run JOB.json|- [--out FILE] [--compact] [--progress]\n"
               "       modeshaper validate JOB.json|-\n"
               "       modeshaper summary RESULT.json|-\n"
               "       modeshaper report RESULT.json --out DIR [--job JOB.json]\n"
               "       modeshaper kinds\n"
               "       modeshaper version\n";
  modeshaper::cli::RemoteUsage();
}

int Emit(const modeshaper::Json& result, const std::string& out_path, bool compact) {
  const std::string text =
      result.dump(compact ? -1 : 2, ' ', false, modeshaper::Json::error_handler_t::replace) + "\n";
  if (out_path.empty()) {
    std::cout << text;
  } else {
    std::ofstream out(out_path, std::ios::binary);
    if (!out || !(out << text)) {
      std::cerr << "modeshaper: cannot write " << out_path << "\n";
      return kUsage;
    }
  }
  return result.value("status", "") == "error" ? kJobFailed : kOk;
}

int Run(const std::vector<std::string>& args, bool validate_only) {
  std::string job_path, out_path;
  bool compact = false, progress = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--out" && i + 1 < args.size()) out_path = args[++i];
    else if (args[i] == "--compact") compact = true;
    else if (args[i] == "--progress") progress = true;
    else if (job_path.empty()) job_path = args[i];
    else {
      Usage();
      return kUsage;
    }
  }
  if (job_path.empty()) {
    Usage();
    return kUsage;
  }
  std::string text;
  if (!modeshaper::cli::ReadInput(job_path, &text)) {
    std::cerr << "modeshaper: cannot read " << job_path << "\n";
    return kUsage;
  }
  if (modeshaper::Json error; !modeshaper::cli::ResolveJobFiles(job_path, &text, &error)) {
    return Emit(error, out_path, compact);
  }
  if (validate_only) return Emit(modeshaper::ValidateJobText(text), out_path, compact);
  modeshaper::JobContext::ProgressFn fn;
  if (progress) {
    fn = [](double f, std::string_view stage) {
      std::cerr << "\r[" << static_cast<int>(f * 100) << "%] " << stage << "          " << std::flush;
      if (f >= 1.0) std::cerr << "\n";
    };
  }
  return Emit(modeshaper::RunJobText(text, fn), out_path, compact);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    Usage();
    return kUsage;
  }
  const std::string cmd = args.front();
  args.erase(args.begin());
  if (cmd == "run") return Run(args, false);
  if (cmd == "validate") return Run(args, true);
  if (cmd == "summary") return modeshaper::cli::Summary(args);
  if (cmd == "report") return modeshaper::cli::Report(args, argv[0]);
  if (cmd == "version") {
    std::cout << MODESHAPER_VERSION << "\n";
    return kOk;
  }
  if (cmd == "kinds") {
    for (const auto& k : modeshaper::JobKinds()) std::cout << k.name << "\t" << k.summary << "\n";
    return kOk;
  }
  if (const int rc = modeshaper::cli::RunRemote(cmd, args); rc >= 0) return rc;
  Usage();
  return kUsage;
}
