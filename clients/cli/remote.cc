// modeshaper submit | status | cancel | servers | watch | plant: the CLI over the C++ SDK.
// Exit codes as for `run`: 0 ok, 1 the job failed (typed error JSON written), 2 usage or I/O
// error, 3 no answer (no server, timeout).
#include "remote.h"

#include <filesystem>

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <iterator>
#include <mutex>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "modeshaper/sdk/client.h"
#include "modeshaper/sdk/plant.h"
#include "read_input.h"
#include "report_command.h"

namespace modeshaper::cli {
namespace {

using Json = nlohmann::json;
using std::chrono::milliseconds;
constexpr int kOk = 0, kJobFailed = 1, kUsage = 2, kNoAnswer = 3;

struct Args {
  std::vector<std::string> positional;
  std::string target, id, out, plant = "plant", client_id, report;
  double timeout_s = 60, deadline_s = 0, wait_s = -1;  // wait_s < 0: the command's default
  long count = 0;
  int retries = 1;
  bool compact = false, progress = false, summary = false;
};

bool Number(const std::string& flag, const std::string& text, double* v) {
  char* end = nullptr;
  *v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !std::isfinite(*v) || *v < 0) {
    std::cerr << "modeshaper: " << flag << " = " << text << ": must be a number >= 0\n";
    return false;
  }
  return true;
}

bool Parse(const std::vector<std::string>& in, Args* a) {
  for (std::size_t i = 0; i < in.size(); ++i) {
    const std::string& f = in[i];
    const bool has = i + 1 < in.size();
    double v = 0;
    if (f == "--target" && has) a->target = in[++i];
    else if (f == "--id" && has) a->id = in[++i];
    else if (f == "--out" && has) a->out = in[++i];
    else if (f == "--report" && has) a->report = in[++i];
    else if (f == "--plant" && has) a->plant = in[++i];
    else if (f == "--client-id" && has) a->client_id = in[++i];
    else if (f == "--timeout" && has) { if (!Number(f, in[++i], &a->timeout_s)) return false; }
    else if (f == "--deadline" && has) { if (!Number(f, in[++i], &a->deadline_s)) return false; }
    else if (f == "--wait" && has) { if (!Number(f, in[++i], &a->wait_s)) return false; }
    else if (f == "--count" && has) { if (!Number(f, in[++i], &v)) return false; a->count = static_cast<long>(v); }
    else if (f == "--retries" && has) { if (!Number(f, in[++i], &v)) return false; a->retries = static_cast<int>(v); }
    else if (f == "--compact") a->compact = true;
    else if (f == "--progress") a->progress = true;
    else if (f == "--summary") a->summary = true;
    else if (f.size() > 1 && f[0] == '-' && f != "-") {
      std::cerr << "modeshaper: unknown or incomplete option " << f << "\n";
      return false;
    } else {
      a->positional.push_back(f);
    }
  }
  return true;
}

milliseconds Ms(double s) { return milliseconds(static_cast<long long>(s * 1000)); }

// --wait, or the command's default. Commands that act (submit, cancel, plant) wait up to 10 s
// for discovery, which returns as soon as the peer is found: on a loaded host discovery can
// take seconds. Commands that only look (status, servers) default to 2 s.
double WaitS(const Args& a, double dflt) { return a.wait_s >= 0 ? a.wait_s : dflt; }
constexpr double kActWait = 10, kLookWait = 2;

// The result document a client sees: the engine's own result, or the engine's error format
// for errors that never reached the engine, so that `submit` and `run` print the same thing.
Json Document(const sdk::Outcome& o) {
  if (!o.result_json.empty()) {
    Json doc = Json::parse(o.result_json, nullptr, false);
    if (!doc.is_discarded()) return doc;
  }
  return {{"status", "error"},
          {"error", {{"code", o.error_code}, {"message", o.error_message}, {"path", o.error_path}}}};
}

// What the service adds to a result; `modeshaper summary` reports the result itself.
void PrintServiceSummary(const sdk::Outcome& o) {
  std::cout << "job        " << sdk::ToHex(o.job_id) << "\n"
            << "server     " << (o.server_id.empty() ? "-" : o.server_id) << "\n"
            << "state      " << sdk::ToString(o.state) << (o.from_store ? " (from the job store)" : "") << "\n"
            << "wall time  " << o.wall_time_s << " s (queue + run, seen by the server)\n";
  if (!o.ok) std::cout << "error      " << o.error_code << " at '" << o.error_path << "': " << o.error_message << "\n";
}

int Emit(const sdk::Outcome& o, const Args& a) {
  const Json doc = Document(o);
  if (a.summary) PrintServiceSummary(o);
  if (!a.summary || !a.out.empty()) {
    const std::string text = doc.dump(a.compact ? -1 : 2, ' ', false, Json::error_handler_t::replace) + "\n";
    if (a.out.empty()) {
      std::cout << text;
    } else {
      std::ofstream out(a.out, std::ios::binary);
      if (!out || !(out << text)) {
        std::cerr << "modeshaper: cannot write " << a.out << "\n";
        return kUsage;
      }
    }
  }
  if (o.error_code == "timeout" || o.error_code == "no_server") {
    std::cerr << "modeshaper: " << o.error_code << ": " << o.error_message << "\n";
    return kNoAnswer;
  }
  return o.ok ? kOk : kJobFailed;
}

void DrawBar(const sdk::Status& s) {
  const int width = 30;
  const int filled = static_cast<int>(std::round(s.progress * width));
  std::cerr << "\r[" << std::string(filled, '#') << std::string(width - filled, '.') << "] " << std::setw(3)
            << static_cast<int>(s.progress * 100) << "% " << sdk::ToString(s.state) << " " << s.stage << "        "
            << std::flush;
}

sdk::ClientOptions ClientOpts(const Args& a, bool only_own) {
  sdk::ClientOptions o;
  o.client_id = a.client_id;
  o.only_own_jobs = only_own;
  o.discovery_timeout = Ms(std::max(WaitS(a, kActWait), 0.1));
  return o;
}

int Submit(const Args& a) {
  if (a.positional.size() != 1) {
    std::cerr << "usage: modeshaper submit JOB.json|- [--target ID] [--id HEX] ...\n";
    return kUsage;
  }
  std::string text;
  if (!ReadInput(a.positional[0], &text)) {
    std::cerr << "modeshaper: cannot read " << a.positional[0] << "\n";
    return kUsage;
  }
  // File references are read here, on the client: the server sees a self-contained job.
  if (Json error; !ResolveJobFiles(a.positional[0], &text, &error)) {
    std::cout << error.dump(a.compact ? -1 : 2) << "\n";
    return kJobFailed;
  }
  sdk::SubmitOptions so;
  so.target = a.target;
  so.deadline_s = a.deadline_s;
  if (!a.id.empty()) {
    so.job_id = sdk::ParseJobId(a.id);
    if (!so.job_id) {
      std::cerr << "modeshaper: --id = " << a.id << ": must be 32 hex digits\n";
      return kUsage;
    }
  }
  if (a.progress) so.progress = DrawBar;
  // --report DIR: the result goes to a file (--out, or DIR/result.json) and is rendered there.
  Args emit = a;
  if (!a.report.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(a.report, ec);
    if (emit.out.empty()) emit.out = (std::filesystem::path(a.report) / "result.json").string();
  }
  sdk::Client client(ClientOpts(a, true));
  sdk::Outcome o = client.Run(text, so, Ms(a.timeout_s), std::max(a.retries, 1));
  if (a.progress) std::cerr << "\n";
  const int rc = Emit(o, emit);
  if (rc != 0 || a.report.empty()) return rc;
  std::vector<std::string> report_args = {emit.out, "--out", a.report};
  if (a.positional[0] != "-") {
    report_args.push_back("--job");
    report_args.push_back(a.positional[0]);
  }
  return Report(report_args, "modeshaper");
}

std::optional<sdk::JobId> IdArg(const Args& a, const char* usage) {
  if (a.positional.size() != 1) {
    std::cerr << usage;
    return std::nullopt;
  }
  auto id = sdk::ParseJobId(a.positional[0]);
  if (!id) std::cerr << "modeshaper: job id = " << a.positional[0] << ": must be 32 hex digits\n";
  return id;
}

int Status(const Args& a) {
  auto id = IdArg(a, "usage: modeshaper status JOB_ID [--wait S] [--summary]\n");
  if (!id) return kUsage;
  sdk::Client client(ClientOpts(a, false));
  if (auto o = client.Lookup(*id, Ms(WaitS(a, kLookWait)))) return Emit(*o, a);
  if (auto s = client.LookupStatus(*id, milliseconds(0))) {
    std::cout << Json{{"job_id", sdk::ToHex(*id)}, {"state", sdk::ToString(s->state)}, {"progress", s->progress},
                      {"stage", s->stage}, {"server_id", s->server_id}, {"message", s->message}}
                     .dump(a.compact ? -1 : 2)
              << "\n";
    return kOk;
  }
  std::cerr << "modeshaper: no server knows job " << sdk::ToHex(*id) << "\n";
  return kNoAnswer;
}

int Cancel(const Args& a) {
  auto id = IdArg(a, "usage: modeshaper cancel JOB_ID [--target ID]\n");
  if (!id) return kUsage;
  sdk::Client client(ClientOpts(a, false));
  std::string target = a.target;
  if (target.empty()) {
    auto s = client.LookupStatus(*id, Ms(WaitS(a, kActWait)));
    if (!s) {
      std::cerr << "modeshaper: no server knows job " << sdk::ToHex(*id) << " (give --target)\n";
      return kNoAnswer;
    }
    target = s->server_id;
  }
  if (!client.WaitForServers(1, Ms(WaitS(a, kActWait)))) {
    std::cerr << "modeshaper: no live server\n";
    return kNoAnswer;
  }
  if (!client.Cancel(*id, target, Ms(std::max(WaitS(a, kActWait), 1.0)))) {
    std::cerr << "modeshaper: server " << target << " did not acknowledge the cancel of " << sdk::ToHex(*id) << "\n";
    return kNoAnswer;
  }
  std::cout << "cancel delivered for " << sdk::ToHex(*id) << " to " << target << "\n";
  return kOk;
}

int Servers(const Args& a) {
  sdk::Client client(ClientOpts(a, true));
  std::this_thread::sleep_for(Ms(WaitS(a, kLookWait)));
  const auto servers = client.Servers();
  std::cout << std::left << std::setw(28) << "SERVER" << std::setw(9) << "VERSION" << std::setw(8) << "WORKERS"
            << std::setw(8) << "QUEUED" << std::setw(8) << "RUNNING" << std::setw(10) << "COMPLETED" << "KINDS\n";
  for (const auto& s : servers) {
    std::string kinds;
    for (const auto& k : s.kinds) kinds += (kinds.empty() ? "" : ",") + k;
    std::cout << std::left << std::setw(28) << s.server_id << std::setw(9) << s.version << std::setw(8) << s.workers
              << std::setw(8) << s.queued << std::setw(8) << s.running << std::setw(10) << s.completed << kinds
              << "\n";
  }
  return servers.empty() ? kNoAnswer : kOk;
}

int Watch(const Args& a) {
  sdk::PlantOptions po;
  po.plant_id = a.plant;
  sdk::PlantLink link(po);
  std::mutex mu;
  std::condition_variable cv;
  long seen = 0;
  bool done = false;
  link.Watch([&](const sdk::PlantState& s) {
    std::ostringstream line;
    line << std::fixed << std::setprecision(3) << "t=" << s.time << " seq=" << s.sequence << " " << s.model
         << " z=[";
    for (std::size_t i = 0; i < s.state.size(); ++i) line << (i ? " " : "") << std::setprecision(5) << s.state[i];
    line << "]";
    std::lock_guard<std::mutex> lock(mu);
    std::cout << line.str() << "\n" << std::flush;
    ++seen;
    if (a.count > 0 && seen >= a.count) {
      done = true;
      cv.notify_all();
      return false;
    }
    return true;
  });
  std::unique_lock<std::mutex> lock(mu);
  cv.wait_for(lock, Ms(a.timeout_s), [&] { return done; });
  link.StopWatching();
  return seen > 0 ? kOk : kNoAnswer;
}

int Plant(const Args& a) {
  static const char* usage = "usage: modeshaper plant load DESIGN.json|RESULT.json | start | stop | reset [--plant ID]\n";
  if (a.positional.empty()) {
    std::cerr << usage;
    return kUsage;
  }
  const std::string& what = a.positional[0];
  sdk::PlantAction action;
  std::string design;
  if (what == "load" && a.positional.size() == 2) {
    action = sdk::PlantAction::kLoad;
    if (!ReadInput(a.positional[1], &design)) {
      std::cerr << "modeshaper: cannot read " << a.positional[1] << "\n";
      return kUsage;
    }
  } else if (what == "start" && a.positional.size() == 1) action = sdk::PlantAction::kStart;
  else if (what == "stop" && a.positional.size() == 1) action = sdk::PlantAction::kStop;
  else if (what == "reset" && a.positional.size() == 1) action = sdk::PlantAction::kReset;
  else {
    std::cerr << usage;
    return kUsage;
  }
  sdk::PlantOptions po;
  po.plant_id = a.plant;
  sdk::PlantLink link(po);
  if (!link.WaitForPlant(Ms(WaitS(a, kActWait)))) {
    std::cerr << "modeshaper: no plant answers on the bus\n";
    return kNoAnswer;
  }
  if (!link.Send(action, design, Ms(std::max(WaitS(a, kActWait), 1.0)))) {
    std::cerr << "modeshaper: plant " << a.plant << " did not acknowledge the " << what << " command\n";
    return kNoAnswer;
  }
  std::cout << "plant " << a.plant << ": " << what << " delivered\n";
  return kOk;
}

}  // namespace

void RemoteUsage() {
  std::cerr << "       modeshaper submit JOB.json|- [--target ID] [--id HEX] [--deadline S] [--timeout S]\n"
               "                         [--retries N] [--out FILE] [--compact] [--progress] [--summary]\n"
               "                         [--report DIR]  (render the result's figures and page into DIR)\n"
               "                         (--summary with --out: service lines on stdout, result in FILE)\n"
               "       modeshaper status JOB_ID [--wait S] [--summary]\n"
               "       modeshaper cancel JOB_ID [--target ID] [--wait S]  (exit 0 once the server acknowledged it)\n"
               "       modeshaper servers [--wait S]\n"
               "       modeshaper watch [--plant ID] [--count N] [--timeout S]\n"
               "       modeshaper plant load FILE|start|stop|reset [--plant ID] [--wait S]  (exit 0 once acknowledged)\n"
               "       --wait S: discovery / answer wait; default 10 s for submit, cancel and plant, 2 s for\n"
               "                 status and servers (it ends as soon as the peer is found)\n";
}

int RunRemote(const std::string& cmd, const std::vector<std::string>& args) {
  static const std::map<std::string, int (*)(const Args&)> commands = {
      {"submit", Submit}, {"status", Status}, {"cancel", Cancel}, {"servers", Servers},
      {"watch", Watch},   {"plant", Plant}};
  auto it = commands.find(cmd);
  if (it == commands.end()) return -1;
  Args a;
  if (!Parse(args, &a)) return kUsage;
  try {
    return it->second(a);
  } catch (const std::exception& e) {
    std::cerr << "modeshaper: " << e.what() << "\n";
    return kNoAnswer;
  }
}

}  // namespace modeshaper::cli
