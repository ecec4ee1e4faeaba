// Service benchmarks (issue 6), every figure beside its baseline measured in the same run:
//   1. a bare Fast DDS request/reply pair (this program's `echo` child process, same profiles,
//      same QoS, same JobRequest payload as the small job, listener-based reception): round
//      trip p50 / p99 sequentially, pairs per second with W in flight;
//   2. a small job through modeshaperd (SDK -> server -> job store -> engine -> reply):
//      round trip p50 / p99 sequentially, jobs per second with W in flight;
//   3. with --plant ID: the plant's PlantState stream as a subscriber receives it: the error of
//      every inter-arrival period against the nominal 1 / rate (p50 / p99 / max), lost samples.
// Usage: service_bench [--server ID] [--count N] [--seconds S] [--inflight W]
//                      [--plant ID --rate HZ --plant-seconds S] [--client-filter on|off]
//                      [--bare-release-delay-ms MS]  (the bare pair's unregister delay, 1000)
//                      [--bare-seconds S]  (the bare pair's throughput phase, default --seconds)
//                      [--bare off]  (no bare pair: the service alone, e.g. for long runs)
//                      [--server-pid PID]  (the server's CPU per job in the throughput phase)
//        service_bench watch PLANT_ID [RATE_HZ [SECONDS]]                (the plant stream only)
//        service_bench echo                                              (the baseline peer)
// service/bench/run.sh starts a private server and plant and runs it.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <cstring>
#include <deque>
#include <iostream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <nlohmann/json.hpp>

#include "bus_common.h"
#include "modeshaper/sdk/client.h"
#include "modeshaper_busPubSubTypes.h"

namespace {

namespace fdds = eprosima::fastdds::dds;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;
using Clock = std::chrono::steady_clock;
using modeshaper::bus::JobRequest;
using modeshaper::bus::PlantState;

constexpr const char* kPingTopic = "modeshaper_bench/ping";
constexpr const char* kPongTopic = "modeshaper_bench/pong";

struct Stats {
  double p50_us = 0, p99_us = 0, max_us = 0, rate = 0;
  std::size_t count = 0, completed = 0;
  // The throughput phase alone: its jobs (pairs), and the CPU (user + system) this process and
  // the peer process (the server, or the echo child) spent in it, µs per job; -1: not measured.
  std::size_t throughput_jobs = 0;
  double self_cpu_us_per_job = -1, peer_cpu_us_per_job = -1;
  std::string stalled;  // non-empty: what was outstanding when no answer came for 10 s
  // Throughput phase: jobs completed in each whole second (how the rate moves over a long run),
  // and its slowest 5 s against its median 5 s (DipRatio).
  std::vector<std::size_t> per_second;
  double dip_ratio = 0;
};

// User + system CPU time of this process so far, all threads (the SDK's DDS threads too).
double ProcessCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_stime.tv_sec + (u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

// User + system CPU time of another process (all its threads), from /proc/PID/stat; < 0 if
// unreadable. Resolution: one clock tick (10 ms), against seconds of CPU per phase.
double PidCpuSeconds(pid_t pid) {
  if (pid <= 0) return -1;
  FILE* f = std::fopen(("/proc/" + std::to_string(pid) + "/stat").c_str(), "r");
  if (f == nullptr) return -1;
  char buf[1024];
  const std::size_t n = std::fread(buf, 1, sizeof buf - 1, f);
  std::fclose(f);
  buf[n] = 0;
  // Fields after the command name (which may hold spaces), from field 3 on: utime is 14, stime 15.
  const char* p = std::strrchr(buf, ')');
  if (p == nullptr) return -1;
  unsigned long long utime = 0, stime = 0;
  if (std::sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %llu %llu", &utime, &stime) != 2) return -1;
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * (v.size() - 1))];
}

// A minimal request/reply pair with the service's QoS on both hops and its request payload:
// ping = the request profile (RELIABLE, KEEP_ALL, VOLATILE), pong = the keyed-state profile
// (RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1 per key), JobRequest samples keyed by a job id.
struct Pair : public fdds::DataReaderListener, public fdds::DataWriterListener {
  fdds::DomainParticipant* participant = nullptr;
  fdds::DataWriter* writer = nullptr;
  fdds::DataReader* reader = nullptr;
  bool echo = false;
  std::mutex mu;
  std::condition_variable cv;
  std::map<std::uint64_t, Clock::time_point> sent;
  std::vector<double> rtt_us;
  // Request instances to release (by the sending thread), with when they were answered: as
  // the SDK does (clients/sdk/src/client.cc, kReleaseDelay), an instance is unregistered only
  // once its answer is `release_delay` old, so that the request has been acknowledged first.
  std::deque<std::pair<std::uint64_t, Clock::time_point>> answered;
  std::chrono::milliseconds release_delay{1000};
  std::atomic<std::uint64_t> received{0};
  std::atomic<std::uint64_t> unregister_failures{0};
  std::vector<double> unregister_us;  // time each unregister_instance call took
  int matched = 0;

  void Open(bool as_echo) {
    echo = as_echo;
    std::string why;
    if (!modeshaper::bus::LoadProfiles("", &why)) throw std::runtime_error(why);
    participant = modeshaper::bus::CreateParticipant(modeshaper::bus::ResolveDomain(-1), "bench", &why);
    if (!participant) throw std::runtime_error(why);
    fdds::TypeSupport ts = modeshaper::bus::RegisterType(participant, new modeshaper::bus::JobRequestPubSubType());
    auto* ping = participant->create_topic(kPingTopic, ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    auto* pong = participant->create_topic(kPongTopic, ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    auto* pub = participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    auto* sub = participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    reader = sub->create_datareader_with_profile(
        echo ? ping : pong, echo ? modeshaper::bus::kRequestReaderProfile : modeshaper::bus::kStateReaderProfile, this);
    writer = pub->create_datawriter_with_profile(
        echo ? pong : ping, echo ? modeshaper::bus::kStateWriterProfile : modeshaper::bus::kRequestWriterProfile, this);
    if (!reader || !writer) throw std::runtime_error("bench endpoints");
  }
  ~Pair() override {
    if (reader) reader->set_listener(nullptr);
    modeshaper::bus::DeleteParticipant(participant);
  }
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& st) override {
    std::lock_guard<std::mutex> lock(mu);
    matched = st.current_count;
    cv.notify_all();
  }
  void on_data_available(fdds::DataReader* r) override {
    JobRequest s;
    fdds::SampleInfo info;
    while (r->take_next_sample(&s, &info) == ReturnCode::RETCODE_OK) {
      if (!info.valid_data) continue;
      if (echo) {
        writer->write(&s);
        if (echo_retention == 0) continue;
        std::uint64_t key = 0;
        std::copy_n(s.job_id().begin(), 8, reinterpret_cast<std::uint8_t*>(&key));
        std::lock_guard<std::mutex> lock(mu);
        answered.emplace_back(key, Clock::now());
        continue;
      }
      const auto now = Clock::now();
      std::uint64_t key = 0;
      std::copy_n(s.job_id().begin(), 8, reinterpret_cast<std::uint8_t*>(&key));
      std::lock_guard<std::mutex> lock(mu);
      auto it = sent.find(key);
      if (it != sent.end()) {
        rtt_us.push_back(std::chrono::duration<double, std::micro>(now - it->second).count());
        sent.erase(it);
      }
      answered.emplace_back(key, now);
      ++received;
      cv.notify_all();
    }
  }
  // Opt-in (MODESHAPER_BENCH_ECHO_RETENTION=N, for runs past the state profile's 200 000
  // instances): the echo's pong instances retained as modeshaperd retains finished jobs on
  // the bus (service/modeshaperd/src/retention.rs): the newest N stay registered, older ones
  // are unregistered once their pong is 1 s old, by the echo's main thread. Off by default:
  // with it (N = 1000) the bare pair fell from 13-26k to 1.2-1.5k pairs/s and once stalled
  // (16 requests outstanding) in a 5 s run on this machine (12 Dec 2026), so it is no floor.
  std::size_t echo_retention = 0;
  void ReleasePongs() {
    if (echo_retention == 0) return;
    std::vector<std::uint64_t> release;
    {
      std::lock_guard<std::mutex> lock(mu);
      const auto now = Clock::now();
      while (answered.size() > echo_retention && now - answered.front().second >= std::chrono::seconds(1)) {
        release.push_back(answered.front().first);
        answered.pop_front();
      }
    }
    for (std::uint64_t k : release) {
      JobRequest r;
      std::copy_n(reinterpret_cast<const std::uint8_t*>(&k), 8, r.job_id().begin());
      if (writer->unregister_instance(&r, fdds::HANDLE_NIL) != ReturnCode::RETCODE_OK) ++unregister_failures;
    }
  }
  void Send(std::uint64_t key, JobRequest& s) {
    // As the SDK does, answered request instances are released; here by the sending thread,
    // never inside the reception callback (which also processes the acknowledgements that
    // the writer's KEEP_ALL history waits for).
    std::vector<std::uint64_t> release;
    {
      std::lock_guard<std::mutex> lock(mu);
      const auto now = Clock::now();
      while (!answered.empty() && now - answered.front().second >= release_delay) {
        release.push_back(answered.front().first);
        answered.pop_front();
      }
      sent[key] = Clock::now();
    }
    for (std::uint64_t k : release) {
      JobRequest r;
      std::copy_n(reinterpret_cast<const std::uint8_t*>(&k), 8, r.job_id().begin());
      const auto t0 = Clock::now();
      if (writer->unregister_instance(&r, fdds::HANDLE_NIL) != ReturnCode::RETCODE_OK) ++unregister_failures;
      unregister_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
    std::copy_n(reinterpret_cast<const std::uint8_t*>(&key), 8, s.job_id().begin());
    {
      std::lock_guard<std::mutex> lock(mu);
      sent[key] = Clock::now();
    }
    writer->write(&s);
  }
};

std::atomic<bool> g_stop{false};

// Fast DDS 2.9.1 participant deletion has hung (minutes, seen several times) in this
// program's processes after tens of thousands of pairs; the benchmark processes therefore
// never delete their participants and leave with _exit (run.sh runs `fastdds shm clean`).
[[noreturn]] void Leave(int rc) {
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  _exit(rc);
}

int Echo() {
  std::signal(SIGTERM, [](int) { g_stop = true; });
  auto* p = new Pair;  // never deleted: see Leave
  if (const char* n = std::getenv("MODESHAPER_BENCH_ECHO_RETENTION")) p->echo_retention = std::strtoul(n, nullptr, 10);
  p->Open(true);
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    p->ReleasePongs();
  }
  Leave(0);
}

// The slowest 5 s of the throughput phase against its median 5 s (consecutive, whole
// seconds): 1 for an even rate, small for a run that collapsed for a while. 0 when the phase
// is shorter than 10 s.
double DipRatio(const std::vector<std::size_t>& per_second) {
  constexpr std::size_t kWindow = 5;
  if (per_second.size() < 2 * kWindow) return 0;
  std::vector<double> windows;
  for (std::size_t i = 0; i + kWindow <= per_second.size(); i += kWindow) {
    double n = 0;
    for (std::size_t k = 0; k < kWindow; ++k) n += static_cast<double>(per_second[i + k]);
    windows.push_back(n);
  }
  std::sort(windows.begin(), windows.end());
  const double median = windows[windows.size() / 2];
  return median > 0 ? windows.front() / median : 0;
}

// Runs `start(i)` then waits for it, `count` times (latency), then keeps `inflight`
// outstanding for `seconds` (throughput). `wait_done(n)` waits until n have completed or 10 s
// pass without progress, and returns how many have completed.
template <class Start, class Done>
Stats Measure(std::size_t count, double seconds, std::size_t inflight, Start start, Done wait_done,
              std::vector<double>* rtt, pid_t peer = -1) {
  Stats st;
  std::size_t done = 0, issued = 0;
  auto stall = [&](const char* phase) {
    st.stalled = std::string(phase) + ": " + std::to_string(issued - done) + " outstanding after " +
                 std::to_string(done) + " completed";
  };
  for (; issued < count;) {
    start(issued++);
    done = wait_done(issued);
    if (done < issued) {
      stall("latency");
      break;
    }
  }
  st.p50_us = Percentile(*rtt, 0.5);
  st.p99_us = Percentile(*rtt, 0.99);
  st.max_us = Percentile(*rtt, 1.0);
  st.count = rtt->size();
  if (!st.stalled.empty()) return st;
  const std::size_t base = done;
  const double self0 = ProcessCpuSeconds(), peer0 = PidCpuSeconds(peer);
  const auto t0 = Clock::now();
  const auto end = t0 + std::chrono::duration<double>(seconds);
  auto tick = t0 + std::chrono::seconds(1);
  std::size_t at_tick = base;
  while (Clock::now() < end) {
    while (issued - done < inflight) start(issued++);
    const std::size_t before = done;
    done = wait_done(done + 1);
    if (done == before) {
      stall("throughput");
      break;
    }
    if (Clock::now() >= tick) {
      st.per_second.push_back(done - at_tick);
      at_tick = done;
      tick += std::chrono::seconds(1);
    }
  }
  if (st.stalled.empty()) {
    done = wait_done(issued);
    if (done < issued) stall("throughput drain");
  }
  st.completed = done;
  st.dip_ratio = DipRatio(st.per_second);
  st.rate = (done - base) / std::chrono::duration<double>(Clock::now() - t0).count();
  st.throughput_jobs = done - base;
  if (st.throughput_jobs > 0) {
    const double jobs = static_cast<double>(st.throughput_jobs), peer1 = PidCpuSeconds(peer);
    st.self_cpu_us_per_job = (ProcessCpuSeconds() - self0) * 1e6 / jobs;
    if (peer0 >= 0 && peer1 >= 0) st.peer_cpu_us_per_job = (peer1 - peer0) * 1e6 / jobs;
  }
  return st;
}

std::string SmallJob() {
  // A small job: the exact response of a damped oscillator, 11 samples (the engine needs tens
  // of microseconds for it; the result reports wall_time_s).
  nlohmann::json job = {
      {"kind", "simulate"},
      {"spec",
       {{"system",
         {{"a", {{"rows", 2}, {"cols", 2}, {"data", {0.0, 1.0, -1.0, -0.1}}}},
          {"b", {{"rows", 2}, {"cols", 1}, {"data", {0.0, 1.0}}}}}},
        {"forcing", {{{"omega", 0.5}, {"amplitude", {1.0}}}}},
        {"duration", 1.0},
        {"sample_rate", 10.0}}}};
  return job.dump();
}

nlohmann::json StatsJson(const Stats& s, const char* rate_name) {
  nlohmann::json j = {{"p50_us", s.p50_us}, {"p99_us", s.p99_us}, {"max_us", s.max_us}, {"latency_samples", s.count},
                      {rate_name, s.rate}, {"throughput_jobs", s.throughput_jobs},
                      {"throughput_self_cpu_us_per_job", s.self_cpu_us_per_job},
                      {"throughput_peer_cpu_us_per_job", s.peer_cpu_us_per_job}};
  if (!s.stalled.empty()) j["stalled"] = s.stalled;
  j["throughput_per_second"] = s.per_second;
  j["throughput_dip_ratio"] = s.dip_ratio;
  return j;
}

// The plant's PlantState stream as received: inter-arrival periods against the nominal one.
struct PlantWatch : public fdds::DataReaderListener {
  std::string plant_id;
  std::mutex mu;
  std::vector<std::int64_t> arrivals_ns;
  std::vector<std::uint64_t> seqs;
  void on_data_available(fdds::DataReader* r) override {
    PlantState s;
    fdds::SampleInfo info;
    while (r->take_next_sample(&s, &info) == ReturnCode::RETCODE_OK) {
      if (!info.valid_data || s.plant_id() != plant_id) continue;
      timespec now{};
      clock_gettime(CLOCK_MONOTONIC, &now);
      std::lock_guard<std::mutex> lock(mu);
      arrivals_ns.push_back(static_cast<std::int64_t>(now.tv_sec) * 1000000000LL + now.tv_nsec);
      seqs.push_back(s.seq());
    }
  }
};

nlohmann::json MeasurePlant(const std::string& plant_id, double rate, double seconds) {
  std::string why;
  if (!modeshaper::bus::LoadProfiles("", &why)) throw std::runtime_error(why);
  auto* p = modeshaper::bus::CreateParticipant(modeshaper::bus::ResolveDomain(-1), "bench-plant-watch", &why);
  if (!p) throw std::runtime_error(why);
  PlantWatch watch;
  watch.plant_id = plant_id;
  fdds::TypeSupport ts = modeshaper::bus::RegisterType(p, new modeshaper::bus::PlantStatePubSubType());
  auto* topic = p->create_topic(modeshaper::bus::kPlantStateTopic, ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  auto* reader = p->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT)
                     ->create_datareader_with_profile(topic, modeshaper::bus::kPlantStateReaderProfile, &watch);
  if (!reader) throw std::runtime_error("plant state reader");
  // Wait for the first sample, then record for `seconds`.
  const auto give_up = Clock::now() + std::chrono::seconds(15);
  while (Clock::now() < give_up) {
    std::lock_guard<std::mutex> lock(watch.mu);
    if (!watch.arrivals_ns.empty()) break;
  }
  {
    std::lock_guard<std::mutex> lock(watch.mu);
    watch.arrivals_ns.clear();
    watch.seqs.clear();
  }
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  reader->set_listener(nullptr);
  std::vector<std::int64_t> t;
  std::vector<std::uint64_t> seq;
  {
    std::lock_guard<std::mutex> lock(watch.mu);
    t = watch.arrivals_ns;
    seq = watch.seqs;
  }
  modeshaper::bus::DeleteParticipant(p);
  const double period_ns = 1e9 / rate;
  std::vector<double> err_us;
  std::uint64_t lost = 0, reordered = 0;
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (seq[i] <= seq[i - 1]) {
      ++reordered;
      continue;
    }
    lost += seq[i] - seq[i - 1] - 1;
    // Period error per published period (a gap after a lost sample spans several).
    const double periods = static_cast<double>(seq[i] - seq[i - 1]);
    err_us.push_back(std::abs((t[i] - t[i - 1]) - periods * period_ns) / 1e3);
  }
  return {{"plant_id", plant_id}, {"rate_hz", rate}, {"received", t.size()}, {"lost", lost}, {"reordered", reordered},
          {"period_error_us", {{"p50", Percentile(err_us, 0.5)}, {"p99", Percentile(err_us, 0.99)},
                               {"p999", Percentile(err_us, 0.999)}, {"max", Percentile(err_us, 1.0)}}}};
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> a(argv + 1, argv + argc);
  if (!a.empty() && a[0] == "echo") return Echo();
  if (a.size() >= 2 && a[0] == "watch") {
    // Only the plant stream: service_bench watch ID [RATE_HZ [SECONDS]].
    const double rate = a.size() > 2 ? std::stod(a[2]) : 1000, secs = a.size() > 3 ? std::stod(a[3]) : 10;
    const nlohmann::json j = {{"plant_state", MeasurePlant(a[1], rate, secs)}};
    std::cout << j.dump(2) << "\n";
    Leave(j["plant_state"]["received"].get<std::size_t>() > 0 ? 0 : 1);
  }
  std::string server, plant;
  std::size_t count = 2000, inflight = 16;
  double seconds = 5, plant_rate = 1000, plant_seconds = 10;
  double bare_seconds = -1;  // the bare pair's throughput phase; < 0: as --seconds
  bool bare_pair = true;      // --bare off: the service alone (long runs without the echo child)
  pid_t server_pid = -1;  // for the server's CPU per job in the throughput phase (run.sh passes it)
  bool client_filter = true;  // the SDK's client_id content filter on statuses and results
  std::chrono::milliseconds bare_release_delay{1000};  // as the SDK's kReleaseDelay; 0: at once
  for (std::size_t i = 0; i + 1 < a.size(); i += 2) {
    if (a[i] == "--server") server = a[i + 1];
    else if (a[i] == "--count") count = std::stoul(a[i + 1]);
    else if (a[i] == "--seconds") seconds = std::stod(a[i + 1]);
    else if (a[i] == "--bare-seconds") bare_seconds = std::stod(a[i + 1]);
    else if (a[i] == "--bare") bare_pair = a[i + 1] != "off";
    else if (a[i] == "--inflight") inflight = std::stoul(a[i + 1]);
    else if (a[i] == "--plant") plant = a[i + 1];
    else if (a[i] == "--rate") plant_rate = std::stod(a[i + 1]);
    else if (a[i] == "--plant-seconds") plant_seconds = std::stod(a[i + 1]);
    else if (a[i] == "--client-filter") client_filter = a[i + 1] != "off";
    else if (a[i] == "--server-pid") server_pid = static_cast<pid_t>(std::stol(a[i + 1]));
    else if (a[i] == "--bare-release-delay-ms") bare_release_delay = std::chrono::milliseconds(std::stol(a[i + 1]));
    else {
      std::cerr << "usage: service_bench [--server ID] [--count N] [--seconds S] [--inflight W] "
                   "[--bare-seconds S] [--bare off] [--plant ID --rate HZ --plant-seconds S] | echo\n";
      return 2;
    }
  }
  if (a.size() % 2 != 0) {
    std::cerr << "service_bench: every option takes a value\n";
    return 2;
  }
  const std::string job = SmallJob();

  // 1. Bare Fast DDS request/reply against an echo child process.
  const pid_t child = bare_pair ? fork() : -1;
  if (child == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);  // never outlive the benchmark
    execl("/proc/self/exe", argv[0], "echo", static_cast<char*>(nullptr));
    _exit(127);
  }
  Stats bare;
  std::uint64_t bare_unregister_failures = 0;
  std::size_t bare_history_left = 0;
  double bare_cpu_us_per_pair = 0;  // this process only (the echo child is not counted)
  if (bare_pair) {
    Pair& p = *new Pair;  // never deleted: see Leave
    p.release_delay = bare_release_delay;
    p.Open(false);
    {
      std::unique_lock<std::mutex> lock(p.mu);
      if (!p.cv.wait_for(lock, std::chrono::seconds(10), [&] { return p.matched > 0; })) {
        std::cerr << "service_bench: the echo peer never matched\n";
        kill(child, SIGTERM);
        Leave(1);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let both directions match
    JobRequest req;
    req.client_id("service-bench");
    req.target(server.empty() ? "s1" : server);
    req.kind("simulate");
    req.job_json(job);
    auto start = [&](std::size_t i) { p.Send(i + 1, req); };
    auto wait_done = [&](std::size_t n) {
      std::unique_lock<std::mutex> lock(p.mu);
      std::uint64_t last = p.received;
      while (p.received < n) {
        if (!p.cv.wait_for(lock, std::chrono::seconds(10), [&] { return p.received >= n || p.received != last; })) break;
        last = p.received;
      }
      return static_cast<std::size_t>(p.received.load());
    };
    const double cpu0 = ProcessCpuSeconds();
    bare = Measure(count, bare_seconds < 0 ? seconds : bare_seconds, inflight, start, wait_done, &p.rtt_us, child);
    bare_cpu_us_per_pair = bare.completed > 0 ? (ProcessCpuSeconds() - cpu0) * 1e6 / bare.completed : 0;
    // The echo peer goes first, so that the pair's participant is deleted with nobody
    // writing to it (a participant deleted mid-stream has hung here once).
    kill(child, SIGTERM);
    for (int i = 0; i < 100 && waitpid(child, nullptr, WNOHANG) == 0; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    kill(child, SIGKILL);
    waitpid(child, nullptr, 0);
    p.reader->set_listener(nullptr);
    // What is left in the request writer's history (everything was answered: ideally 0;
    // leftovers are what each later removal searches past, see Pair::answered).
    std::size_t left = 0;
    p.writer->clear_history(&left);
    bare_history_left = left;
    bare_unregister_failures = p.unregister_failures;
    std::cerr << "bare: unregister_instance p50 " << Percentile(p.unregister_us, 0.5) << " us, p99 "
              << Percentile(p.unregister_us, 0.99) << " us over " << p.unregister_us.size() << " calls\n";
  }
  if (bare_pair) std::cerr << "bare Fast DDS: p50 " << bare.p50_us << " us, p99 " << bare.p99_us << " us, " << bare.rate
            << " pairs/s" << (bare.stalled.empty() ? "" : " STALLED " + bare.stalled) << "\n";

  // 2. The same through modeshaperd.
  modeshaper::sdk::ClientOptions copts;
  copts.client_id = "service-bench";
  copts.only_own_jobs = client_filter;
  modeshaper::sdk::Client& client = *new modeshaper::sdk::Client(copts);  // never deleted: see Leave
  if (!client.WaitForServers(1, std::chrono::seconds(10))) {
    std::cerr << "service_bench: no modeshaperd on the domain\n";
    Leave(1);
  }
  std::vector<double> rtt, engine_s, server_s;
  std::vector<std::string> results;  // result JSON of every job, parsed after the run
  std::deque<std::pair<modeshaper::sdk::Job, Clock::time_point>> outstanding;
  std::size_t done = 0, failures = 0;
  std::string first_error;
  modeshaper::sdk::SubmitOptions so;
  so.target = server;
  auto start = [&](std::size_t) {
    const auto t = Clock::now();  // before Submit: its request write is part of the round trip
    outstanding.emplace_back(client.Submit(job, so), t);
  };
  auto wait_done = [&](std::size_t n) {
    while (done < n && !outstanding.empty()) {
      auto& [j, t] = outstanding.front();
      modeshaper::sdk::Outcome o = j.Wait(std::chrono::seconds(10));
      if (o.error_code == "timeout") break;
      rtt.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t).count());
      server_s.push_back(o.wall_time_s * 1e6);
      // Parsed after the run: this program's own analysis is not the service's cost (it was
      // ~15 % of this process's CPU inside the timed loop; the bare pair parses nothing).
      results.push_back(std::move(o.result_json));
      if (!o.ok) {
        ++failures;
        if (first_error.empty()) first_error = o.error_code + ": " + o.error_message;
      }
      outstanding.pop_front();
      ++done;
    }
    return done;
  };
  const double cpu0 = ProcessCpuSeconds();
  const Stats svc = Measure(count, seconds, inflight, start, wait_done, &rtt, server_pid);
  const double client_cpu_us_per_job = svc.completed > 0 ? (ProcessCpuSeconds() - cpu0) * 1e6 / svc.completed : 0;
  for (const std::string& r : results) {
    const auto doc = nlohmann::json::parse(r, nullptr, false);
    if (!doc.is_discarded() && doc.contains("wall_time_s")) engine_s.push_back(doc["wall_time_s"].get<double>() * 1e6);
  }
  if (failures > 0) std::cerr << "service_bench: " << failures << " jobs failed, first: " << first_error << "\n";
  std::cerr << "service: p50 " << svc.p50_us << " us, p99 " << svc.p99_us << " us, " << svc.rate << " jobs/s, CPU per job"
            << " in the throughput phase: server " << svc.peer_cpu_us_per_job << " us, client " << svc.self_cpu_us_per_job << " us"
            << ", slowest 5 s / median 5 s " << svc.dip_ratio
            << (svc.stalled.empty() ? "" : " STALLED " + svc.stalled) << "\n";

  nlohmann::json out = {
      {"count", count}, {"inflight", inflight}, {"seconds", seconds}, {"client_filter", client_filter},
      {"service_small_job", StatsJson(svc, "jobs_per_s")},
      {"targets", {{"p50_us", 500}, {"p99_us", 2000}, {"jobs_per_s", 5000}}},
      {"service_breakdown_us",
       {{"server_wall_p50", Percentile(server_s, 0.5)}, {"server_wall_p99", Percentile(server_s, 0.99)},
        {"engine_p50", Percentile(engine_s, 0.5)}, {"engine_p99", Percentile(engine_s, 0.99)}}}};
  if (bare_pair) {
    out["bare_fastdds"] = StatsJson(bare, "pairs_per_s");
    out["ratio_service_over_bare"] = {{"p50", svc.p50_us / bare.p50_us}, {"p99", svc.p99_us / bare.p99_us},
                                      {"throughput", bare.rate > 0 ? svc.rate / bare.rate : 0}};
  }
  out["service_small_job"]["failures"] = failures;
  out["service_small_job"]["client_cpu_us_per_job"] = client_cpu_us_per_job;
  const modeshaper::sdk::AnswerChecks checks = client.answer_checks();
  out["service_small_job"]["answers_taken"] = {{"by_identity", checks.by_identity}, {"by_hash", checks.by_hash},
                                               {"without_hash", checks.without_hash}, {"refused", checks.refused}};
  if (bare_pair) {
    out["bare_fastdds"]["client_cpu_us_per_pair"] = bare_cpu_us_per_pair;
    out["bare_fastdds"]["unregister_failures"] = bare_unregister_failures;
    out["bare_fastdds"]["request_history_left"] = bare_history_left;
  }
  if (!plant.empty()) {
    out["plant_state"] = MeasurePlant(plant, plant_rate, plant_seconds);
    const auto& e = out["plant_state"]["period_error_us"];
    std::cerr << "plant " << plant << " @ " << plant_rate << " Hz as received: period error p50 " << e["p50"]
              << " us, p99 " << e["p99"] << " us, max " << e["max"] << " us, lost " << out["plant_state"]["lost"] << "\n";
  }
  std::cout << out.dump(2) << "\n";
  const bool stalled = !bare.stalled.empty() || !svc.stalled.empty();
  Leave(failures > 0 || stalled ? 1 : 0);
}
