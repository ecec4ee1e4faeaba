// Service benchmarks (issue 6), every figure beside its baseline measured in the same run:
//   1. a bare Fast DDS request/reply pair (this program's `echo` child process, same profiles,
//      same listener-based reception): round trip p50 / p99, pairs per second with W in flight;
//   2. a small job through modeshaperd (SDK -> server -> job store -> engine -> reply):
//      round trip p50 / p99, jobs per second with W in flight.
// Usage: service_bench [--server ID] [--count N] [--seconds S] [--inflight W]   (needs a server)
//        service_bench echo                                                    (the baseline peer)
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <deque>
#include <iostream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <sys/prctl.h>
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
#include <nlohmann/json.hpp>

#include "bus_common.h"
#include "modeshaper/sdk/client.h"
#include "modeshaper_busPubSubTypes.h"

namespace {

namespace fdds = eprosima::fastdds::dds;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;
using Clock = std::chrono::steady_clock;
using modeshaper::bus::JobRequest;

constexpr const char* kPingTopic = "modeshaper_bench/ping";
constexpr const char* kPongTopic = "modeshaper_bench/pong";

struct Stats {
  double p50_us = 0, p99_us = 0, rate = 0;
  std::size_t count = 0;
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * (v.size() - 1))];
}

// A minimal request/reply endpoint pair on JobRequest samples (a 100-byte-ish payload).
struct Pair : public fdds::DataReaderListener, public fdds::DataWriterListener {
  fdds::DomainParticipant* participant = nullptr;
  fdds::DataWriter* writer = nullptr;
  fdds::DataReader* reader = nullptr;
  bool echo = false;
  std::mutex mu;
  std::condition_variable cv;
  std::map<std::uint64_t, Clock::time_point> sent;
  std::vector<double> rtt_us;
  std::atomic<std::uint64_t> received{0};
  int matched = 0;

  void Open(bool as_echo) {
    echo = as_echo;
    std::string why;
    if (!modeshaper::bus::LoadProfiles("", &why)) throw std::runtime_error(why);
    participant = modeshaper::bus::CreateParticipant(modeshaper::bus::ResolveDomain(-1), "bench", &why);
    if (!participant) throw std::runtime_error(why);
    fdds::TypeSupport ts(new modeshaper::bus::JobRequestPubSubType());
    ts.register_type(participant);
    auto* ping = participant->create_topic(kPingTopic, ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    auto* pong = participant->create_topic(kPongTopic, ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    auto* pub = participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    auto* sub = participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    reader = sub->create_datareader_with_profile(
        echo ? ping : pong, echo ? modeshaper::bus::kRequestReaderProfile : modeshaper::bus::kStateReaderProfile, this);
    // Requests with the request profile, replies with the keyed-state profile: the QoS the
    // service uses for the same two hops.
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
      // As the SDK does: release the answered request's instance.
      writer->unregister_instance(&s, fdds::HANDLE_NIL);
      ++received;
      cv.notify_all();
    }
  }
  void Send(std::uint64_t key, const std::string& payload) {
    JobRequest s;
    std::copy_n(reinterpret_cast<const std::uint8_t*>(&key), 8, s.job_id().begin());
    s.job_json(payload);
    {
      std::lock_guard<std::mutex> lock(mu);
      sent[key] = Clock::now();
    }
    writer->write(&s);
  }
};

std::atomic<bool> g_stop{false};

int Echo() {
  std::signal(SIGTERM, [](int) { g_stop = true; });
  Pair p;
  p.Open(true);
  while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  return 0;
}

// Runs `one(key)` sequentially `count` times, then with `inflight` outstanding for `seconds`.
template <class Start, class Done>
Stats Measure(std::size_t count, double seconds, std::size_t inflight, Start start, Done wait_done,
              std::vector<double>* rtt) {
  Stats st;
  for (std::size_t i = 0; i < count; ++i) {
    start(i);
    wait_done(i + 1);
  }
  st.p50_us = Percentile(*rtt, 0.5);
  st.p99_us = Percentile(*rtt, 0.99);
  st.count = rtt->size();
  // Throughput: keep `inflight` outstanding.
  std::size_t issued = count, completed_base = count;
  const auto t0 = Clock::now();
  const auto end = t0 + std::chrono::duration<double>(seconds);
  std::size_t done = completed_base;
  while (Clock::now() < end) {
    while (issued - done < inflight) start(issued++);
    done = wait_done(done + 1);
  }
  done = wait_done(issued);
  st.rate = (done - completed_base) / std::chrono::duration<double>(Clock::now() - t0).count();
  return st;
}

std::string SmallJob() {
  // A small job: the exact response of a damped oscillator, 11 samples (the engine needs about
  // 0.2 ms for it on this machine; `modeshaper run` reports its wall_time_s).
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

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> a(argv + 1, argv + argc);
  if (!a.empty() && a[0] == "echo") return Echo();
  std::string server;
  std::size_t count = 2000, inflight = 16;
  double seconds = 5;
  for (std::size_t i = 0; i + 1 < a.size(); i += 2) {
    if (a[i] == "--server") server = a[i + 1];
    else if (a[i] == "--count") count = std::stoul(a[i + 1]);
    else if (a[i] == "--seconds") seconds = std::stod(a[i + 1]);
    else if (a[i] == "--inflight") inflight = std::stoul(a[i + 1]);
    else {
      std::cerr << "usage: service_bench [--server ID] [--count N] [--seconds S] [--inflight W] | echo\n";
      return 2;
    }
  }

  // 1. Bare Fast DDS request/reply against an echo child process.
  const pid_t child = fork();
  if (child == 0) {
    prctl(PR_SET_PDEATHSIG, SIGTERM);  // never outlive the benchmark
    execl("/proc/self/exe", argv[0], "echo", static_cast<char*>(nullptr));
    _exit(127);
  }
  Stats bare;
  {
    Pair p;
    p.Open(false);
    {
      std::unique_lock<std::mutex> lock(p.mu);
      if (!p.cv.wait_for(lock, std::chrono::seconds(10), [&] { return p.matched > 0; })) {
        std::cerr << "service_bench: the echo peer never matched\n";
        kill(child, SIGTERM);
        return 1;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let both directions match
    const std::string payload(100, 'x');
    auto start = [&](std::size_t i) { p.Send(i + 1, payload); };
    auto wait_done = [&](std::size_t n) {
      std::unique_lock<std::mutex> lock(p.mu);
      p.cv.wait_for(lock, std::chrono::seconds(5), [&] { return p.received >= n; });
      return static_cast<std::size_t>(p.received.load());
    };
    bare = Measure(count, seconds, inflight, start, wait_done, &p.rtt_us);
  }
  kill(child, SIGTERM);
  waitpid(child, nullptr, 0);

  // 2. The same through modeshaperd.
  modeshaper::sdk::ClientOptions copts;
  copts.client_id = "service-bench";
  modeshaper::sdk::Client client(copts);
  if (!client.WaitForServers(1, std::chrono::seconds(10))) {
    std::cerr << "service_bench: no modeshaperd on the domain\n";
    return 1;
  }
  const std::string job = SmallJob();
  std::mutex mu;
  std::vector<double> rtt;
  std::deque<std::pair<modeshaper::sdk::Job, Clock::time_point>> outstanding;
  std::size_t done = 0, failures = 0;
  std::string first_error;
  modeshaper::sdk::SubmitOptions so;
  so.target = server;
  auto start = [&](std::size_t) { outstanding.emplace_back(client.Submit(job, so), Clock::now()); };
  auto wait_done = [&](std::size_t n) {
    while (done < n && !outstanding.empty()) {
      auto& [j, t] = outstanding.front();
      const modeshaper::sdk::Outcome o = j.Wait(std::chrono::seconds(10));
      rtt.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t).count());
      if (!o.ok) {
        ++failures;
        if (first_error.empty()) first_error = o.error_code + ": " + o.error_message;
      }
      outstanding.pop_front();
      ++done;
    }
    return done;
  };
  const Stats svc = Measure(count, seconds, inflight, start, wait_done, &rtt);
  if (failures > 0) std::cerr << "service_bench: " << failures << " jobs failed, first: " << first_error << "\n";

  nlohmann::json out = {
      {"count", count}, {"inflight", inflight}, {"seconds", seconds},
      {"bare_fastdds", {{"p50_us", bare.p50_us}, {"p99_us", bare.p99_us}, {"pairs_per_s", bare.rate}}},
      {"service_small_job", {{"p50_us", svc.p50_us}, {"p99_us", svc.p99_us}, {"jobs_per_s", svc.rate}, {"failures", failures}}},
      {"ratio_service_over_bare", {{"p50", svc.p50_us / bare.p50_us}, {"p99", svc.p99_us / bare.p99_us},
                                   {"throughput", svc.rate / bare.rate}}}};
  std::cout << out.dump(2) << "\n";
  return failures > 0 ? 1 : 0;
}
