// modeshaper-plant: a simulated plant on the bus. It takes a design from a PlantCommand (or
// --design FILE), simulates it in real time and publishes PlantState at --rate Hz.
//   modeshaper-plant [--plant-id ID] [--rate HZ] [--design FILE] [--plant linear|nonlinear]
//                    [--start] [--duration S] [--jitter-report FILE] [--domain N] [--profiles XML]
// Exits 0 on SIGTERM / SIGINT or after --duration, 2 on bad arguments or design.
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <iterator>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <time.h>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "bus_common.h"
#include "jitter.h"
#include "modeshaper_busPubSubTypes.h"
#include "plant_model.h"

namespace {

namespace fdds = eprosima::fastdds::dds;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;
using modeshaper::plant::Design;

constexpr double kMaxRate = 1000.0;
std::atomic<bool> g_stop{false};

struct Options {
  std::string plant_id = "plant";
  double rate = 100.0;
  std::string design_path;
  std::string plant_kind;  // overrides the design's "plant"
  bool start = false;
  double duration = 0;
  std::string jitter_report;
  int domain = -1;
  std::string profiles;
};

bool ParseOptions(int argc, char** argv, Options* o) {
  std::vector<std::string> a(argv + 1, argv + argc);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const bool has = i + 1 < a.size();
    auto number = [&](double* v) {
      const std::string& t = a[++i];
      char* end = nullptr;
      *v = std::strtod(t.c_str(), &end);
      if (end == t.c_str() || *end != '\0' || !std::isfinite(*v)) {
        std::cerr << "modeshaper-plant: " << a[i - 1] << " = " << t << ": must be a number\n";
        return false;
      }
      return true;
    };
    double v = 0;
    if (a[i] == "--plant-id" && has) o->plant_id = a[++i];
    else if (a[i] == "--rate" && has) { if (!number(&o->rate)) return false; }
    else if (a[i] == "--design" && has) o->design_path = a[++i];
    else if (a[i] == "--plant" && has) o->plant_kind = a[++i];
    else if (a[i] == "--start") o->start = true;
    else if (a[i] == "--duration" && has) { if (!number(&o->duration)) return false; }
    else if (a[i] == "--jitter-report" && has) o->jitter_report = a[++i];
    else if (a[i] == "--domain" && has) { if (!number(&v)) return false; o->domain = static_cast<int>(v); }
    else if (a[i] == "--profiles" && has) o->profiles = a[++i];
    else {
      std::cerr << "modeshaper-plant: unknown or incomplete option " << a[i] << "\n";
      return false;
    }
  }
  if (!(o->rate > 0 && o->rate <= kMaxRate)) {
    std::cerr << "modeshaper-plant: --rate = " << o->rate << ": must be in (0, 1000]\n";
    return false;
  }
  if (o->duration < 0) {
    std::cerr << "modeshaper-plant: --duration = " << o->duration << ": must be >= 0\n";
    return false;
  }
  if (!o->plant_kind.empty() && o->plant_kind != "linear" && o->plant_kind != "nonlinear") {
    std::cerr << "modeshaper-plant: --plant = " << o->plant_kind << ": must be linear or nonlinear\n";
    return false;
  }
  return true;
}

// The running simulation; commands arrive on a DDS thread, steps happen on the main loop.
class Simulation : public fdds::DataReaderListener {
 public:
  explicit Simulation(std::string plant_kind) : plant_kind_(std::move(plant_kind)) {}

  // Returns an error message, or "" when the design was loaded.
  std::string Load(const std::string& text) {
    nlohmann::json doc = nlohmann::json::parse(text, nullptr, false);
    if (doc.is_discarded()) return "design is not valid JSON";
    if (!plant_kind_.empty() && doc.is_object()) doc["plant"] = plant_kind_;
    try {
      Design d = modeshaper::plant::ReadDesign(doc);
      auto plant = modeshaper::plant::MakePlant(d);
      std::lock_guard<std::mutex> lock(mu_);
      plant_ = std::move(plant);
      std::cerr << "modeshaper-plant: loaded a " << plant_->name() << " design with " << d.a.rows()
                << " states and " << d.b.cols() << " inputs\n";
      return "";
    } catch (const std::exception& e) {
      return e.what();
    }
  }

  void on_data_available(fdds::DataReader* reader) override {
    modeshaper::bus::PlantCommand c;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&c, &info) == ReturnCode::RETCODE_OK) {
      if (!info.valid_data || c.plant_id() != plant_id) continue;
      switch (c.action()) {
        case modeshaper::bus::PLANT_ACTION_LOAD:
          if (const std::string err = Load(c.design_json()); !err.empty()) {
            std::cerr << "modeshaper-plant: design rejected: " << err << "\n";
          }
          break;
        case modeshaper::bus::PLANT_ACTION_START: running = true; break;
        case modeshaper::bus::PLANT_ACTION_STOP: running = false; break;
        case modeshaper::bus::PLANT_ACTION_RESET: {
          std::lock_guard<std::mutex> lock(mu_);
          if (plant_) plant_->Reset();
          break;
        }
        default: std::cerr << "modeshaper-plant: ignoring unknown action " << static_cast<int>(c.action()) << "\n";
      }
    }
  }

  // One tick: advance (when running) and fill the sample. False when there is no design.
  bool Tick(double dt, modeshaper::bus::PlantState* s) {
    std::lock_guard<std::mutex> lock(mu_);
    if (!plant_) return false;
    if (running) plant_->Step(dt);
    const Eigen::VectorXd& z = plant_->state();
    const Eigen::VectorXd u = plant_->input();
    s->time(plant_->time());
    s->state().assign(z.data(), z.data() + z.size());
    s->input().assign(u.data(), u.data() + u.size());
    s->model(plant_->name());
    s->running(running.load());
    return true;
  }

  std::string plant_id;
  std::atomic<bool> running{false};

 private:
  std::string plant_kind_;
  std::mutex mu_;
  std::unique_ptr<modeshaper::plant::Plant> plant_;
};

bool ReadFile(const std::string& path, std::string* text) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  text->assign(std::istreambuf_iterator<char>(in), {});
  return true;
}

timespec Add(timespec t, long ns) {
  t.tv_nsec += ns;
  while (t.tv_nsec >= 1000000000L) {
    t.tv_nsec -= 1000000000L;
    ++t.tv_sec;
  }
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  if (!ParseOptions(argc, argv, &opt)) return 2;
  Simulation sim(opt.plant_kind);
  sim.plant_id = opt.plant_id;
  if (!opt.design_path.empty()) {
    std::string text;
    if (!ReadFile(opt.design_path, &text)) {
      std::cerr << "modeshaper-plant: cannot read " << opt.design_path << "\n";
      return 2;
    }
    if (const std::string err = sim.Load(text); !err.empty()) {
      std::cerr << "modeshaper-plant: " << opt.design_path << ": " << err << "\n";
      return 2;
    }
  }
  sim.running = opt.start;

  std::string why;
  if (!modeshaper::bus::LoadProfiles(opt.profiles, &why)) {
    std::cerr << "modeshaper-plant: " << why << "\n";
    return 2;
  }
  auto* participant = modeshaper::bus::CreateParticipant(modeshaper::bus::ResolveDomain(opt.domain),
                                                         "modeshaper-plant:" + opt.plant_id, &why);
  if (participant == nullptr) {
    std::cerr << "modeshaper-plant: " << why << "\n";
    return 2;
  }
  fdds::TypeSupport state_type = modeshaper::bus::RegisterType(participant, new modeshaper::bus::PlantStatePubSubType());
  fdds::TypeSupport cmd_type = modeshaper::bus::RegisterType(participant, new modeshaper::bus::PlantCommandPubSubType());
  auto* state_topic = participant->create_topic(modeshaper::bus::kPlantStateTopic, state_type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  auto* cmd_topic = participant->create_topic(modeshaper::bus::kPlantCommandTopic, cmd_type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  auto* writer = participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT)
                     ->create_datawriter_with_profile(state_topic, modeshaper::bus::kPlantStateWriterProfile);
  auto* reader = participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT)
                     ->create_datareader_with_profile(cmd_topic, modeshaper::bus::kPlantCommandReaderProfile, &sim);
  if (writer == nullptr || reader == nullptr) {
    std::cerr << "modeshaper-plant: cannot create the plant endpoints (check the profiles)\n";
    modeshaper::bus::DeleteParticipant(participant);
    return 2;
  }
  std::signal(SIGTERM, [](int) { g_stop = true; });
  std::signal(SIGINT, [](int) { g_stop = true; });
  std::cerr << "modeshaper-plant: '" << opt.plant_id << "' publishing at " << opt.rate << " Hz\n";

  // Absolute-time ticks (clock_nanosleep TIMER_ABSTIME) so that jitter never accumulates.
  const long period_ns = static_cast<long>(std::llround(1e9 / opt.rate));
  const double dt = period_ns / 1e9;
  modeshaper::plant::Jitter jitter(period_ns);
  timespec next{};
  clock_gettime(CLOCK_MONOTONIC, &next);
  const timespec begin = next;
  modeshaper::bus::PlantState sample;
  sample.plant_id(opt.plant_id);
  std::uint64_t seq = 0;
  int rc = 0;
  while (!g_stop) {
    next = Add(next, period_ns);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr);
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    try {
      if (sim.Tick(dt, &sample)) {
        sample.seq(++seq);
        writer->write(&sample);
        jitter.Record(now);
      }
    } catch (const std::exception& e) {
      std::cerr << "modeshaper-plant: " << e.what() << "; stopped\n";
      sim.running = false;
    }
    if (opt.duration > 0 && (now.tv_sec - begin.tv_sec) + (now.tv_nsec - begin.tv_nsec) / 1e9 >= opt.duration) break;
  }
  if (!opt.jitter_report.empty()) {
    std::ofstream out(opt.jitter_report);
    out << jitter.ReportJson() << "\n";
    if (!out) {
      std::cerr << "modeshaper-plant: cannot write " << opt.jitter_report << "\n";
      rc = 2;
    }
  }
  reader->set_listener(nullptr);
  modeshaper::bus::DeleteParticipant(participant);
  std::cerr << "modeshaper-plant: stopped after " << seq << " states\n";
  return rc;
}
