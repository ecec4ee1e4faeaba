// The server's Fast DDS endpoints behind the C ABI of server_bus.h.
//   job_request  reader; samples whose target is another server are skipped on arrival
//   job_control  reader; likewise
// Not a DDS ContentFilteredTopic: Fast DDS 2.9 applies content filters to key-only
// unregister samples too (fixed upstream in eProsima/Fast-DDS#4876, not in Debian 12's 2.9.1),
// and the SDK unregisters every request instance once answered, which made servers crash in
// the SQL filter's DynamicData (the request stall seen in the benchmark had another cause:
// unregister_instance called from the reception callback, see clients/sdk/src/client.cc).
//   job_status   writer, keyed TRANSIENT_LOCAL state
//   job_result   writer, keyed TRANSIENT_LOCAL state, related_sample_identity = the request's
// The status and result writers come in generations (msb_server_rotate_state_writers): the
// host retires the current pair after a number of answers, the next pair (created one
// rotation ahead, so readers have matched it) takes over, and a retired pair is deleted with
// every instance it holds once the host's retention window has moved past it (server_bus.h).
//   server_info  writer, liveliness AUTOMATIC
#include "modeshaper/bus/server_bus.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <vector>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/WriteParams.h>

#include "bus_common.h"
#include "modeshaper_busPubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;
using modeshaper::bus::JobControl;
using modeshaper::bus::JobRequest;

namespace {

msb_sample_identity PackIdentity(const rtps::SampleIdentity& id) {
  msb_sample_identity out{};
  std::memcpy(out.bytes, id.writer_guid().guidPrefix.value, 12);
  std::memcpy(out.bytes + 12, id.writer_guid().entityId.value, 4);
  const std::int32_t high = id.sequence_number().high;
  const std::uint32_t low = id.sequence_number().low;
  std::memcpy(out.bytes + 16, &high, 4);
  std::memcpy(out.bytes + 20, &low, 4);
  out.valid = 1;
  return out;
}

rtps::SampleIdentity UnpackIdentity(const msb_sample_identity& in) {
  rtps::SampleIdentity id;
  std::memcpy(id.writer_guid().guidPrefix.value, in.bytes, 12);
  std::memcpy(id.writer_guid().entityId.value, in.bytes + 12, 4);
  std::int32_t high = 0;
  std::uint32_t low = 0;
  std::memcpy(&high, in.bytes + 16, 4);
  std::memcpy(&low, in.bytes + 20, 4);
  id.sequence_number() = rtps::SequenceNumber_t(high, low);
  return id;
}

void CopyError(char* error, std::size_t len, const std::string& why) {
  if (error == nullptr || len == 0) return;
  const std::size_t n = std::min(len - 1, why.size());
  std::memcpy(error, why.data(), n);
  error[n] = '\0';
}

void SetId(modeshaper::bus::JobId* dst, const std::uint8_t* src) { std::memcpy(dst->data(), src, 16); }

}  // namespace

struct msb_server {
  msb_server_config config{};
  std::string server_id;
  std::atomic<bool> stopping{false};
  std::atomic<std::uint64_t> status_seq{0};
  std::atomic<int> matched{0};
  fdds::DomainParticipant* participant = nullptr;
  fdds::Publisher* publisher = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  fdds::DataReader* request_reader = nullptr;
  fdds::DataReader* control_reader = nullptr;
  fdds::Topic* status_topic = nullptr;
  fdds::Topic* result_topic = nullptr;
  // One generation of the keyed state writers.
  struct StateWriters {
    fdds::DataWriter* status = nullptr;
    fdds::DataWriter* result = nullptr;
    std::uint64_t generation = 0;
  };
  StateWriters state;                 // publishes go here
  StateWriters next;                  // the following generation, created ahead (or empty)
  std::vector<StateWriters> retired;  // older generations, until the host deletes them
  fdds::DataWriter* info_writer = nullptr;
  std::mutex info_mu;  // ServerInfo samples are assembled from several host threads
  // Publishes and releases hold it shared; msb_server_stop and the writer rotation and
  // retirement exclusively, so that no write runs into a writer being replaced or deleted.
  std::shared_mutex entities_mu;
  bool deleted = false;

  class RequestListener : public fdds::DataReaderListener {
   public:
    explicit RequestListener(msb_server* s) : s_(s) {}
    void on_data_available(fdds::DataReader* reader) override {
      JobRequest req;
      fdds::SampleInfo info;
      while (reader->take_next_sample(&req, &info) == ReturnCode::RETCODE_OK) {
        if (!info.valid_data || s_->stopping.load() || req.target() != s_->server_id) continue;
        msb_request r{};
        r.job_id = req.job_id().data();
        r.client_id = req.client_id().c_str();
        r.target = req.target().c_str();
        r.kind = req.kind().c_str();
        r.job_json = req.job_json().data();
        r.job_json_len = req.job_json().size();
        r.deadline_s = req.deadline_s();
        r.identity = PackIdentity(info.sample_identity);
        s_->config.on_request(s_->config.user, &r);
      }
    }
    void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus& st) override {
      s_->matched.store(st.current_count);
    }

   private:
    msb_server* s_;
  };

  class ControlListener : public fdds::DataReaderListener {
   public:
    explicit ControlListener(msb_server* s) : s_(s) {}
    void on_data_available(fdds::DataReader* reader) override {
      JobControl c;
      fdds::SampleInfo info;
      while (reader->take_next_sample(&c, &info) == ReturnCode::RETCODE_OK) {
        if (!info.valid_data || s_->stopping.load() || c.target() != s_->server_id) continue;
        s_->config.on_control(s_->config.user, c.job_id().data(), static_cast<int>(c.action()),
                              c.client_id().c_str());
      }
    }

   private:
    msb_server* s_;
  };

  RequestListener request_listener{this};
  ControlListener control_listener{this};
};

namespace {

bool ValidServerId(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  return std::all_of(id.begin(), id.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
           c == '_' || c == '.';
  });
}

fdds::Topic* MakeTopic(fdds::DomainParticipant* p, const char* name, fdds::TopicDataType* type) {
  fdds::TypeSupport ts = modeshaper::bus::RegisterType(p, type);
  return p->create_topic(name, ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
}

// A new generation of status and result writers (both or neither).
bool MakeStateWriters(msb_server* s, msb_server::StateWriters* out) {
  using modeshaper::bus::kStateWriterProfile;
  fdds::DataWriter* status = s->publisher->create_datawriter_with_profile(s->status_topic, kStateWriterProfile);
  fdds::DataWriter* result = s->publisher->create_datawriter_with_profile(s->result_topic, kStateWriterProfile);
  if (!status || !result) {
    if (status) s->publisher->delete_datawriter(status);
    if (result) s->publisher->delete_datawriter(result);
    return false;
  }
  out->status = status;
  out->result = result;
  return true;
}

bool Build(msb_server* s, std::string* why) {
  const auto& cfg = s->config;
  if (!modeshaper::bus::LoadProfiles(cfg.profiles_path ? cfg.profiles_path : "", why)) return false;
  const int domain = modeshaper::bus::ResolveDomain(cfg.domain);
  s->participant = modeshaper::bus::CreateParticipant(domain, "modeshaperd:" + s->server_id, why);
  if (s->participant == nullptr) return false;
  auto* p = s->participant;
  fdds::Topic* request = MakeTopic(p, modeshaper::bus::kRequestTopic, new modeshaper::bus::JobRequestPubSubType());
  fdds::Topic* control = MakeTopic(p, modeshaper::bus::kControlTopic, new modeshaper::bus::JobControlPubSubType());
  fdds::Topic* status = MakeTopic(p, modeshaper::bus::kStatusTopic, new modeshaper::bus::JobStatusPubSubType());
  fdds::Topic* result = MakeTopic(p, modeshaper::bus::kResultTopic, new modeshaper::bus::JobResultPubSubType());
  fdds::Topic* info = MakeTopic(p, modeshaper::bus::kServerInfoTopic, new modeshaper::bus::ServerInfoPubSubType());
  if (!request || !control || !status || !result || !info) {
    *why = "cannot create the job topics";
    return false;
  }
  s->publisher = p->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  s->subscriber = p->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!s->publisher || !s->subscriber) {
    *why = "cannot create the publisher and subscriber";
    return false;
  }
  using modeshaper::bus::kServerInfoWriterProfile;
  s->status_topic = status;
  s->result_topic = result;
  bool state = MakeStateWriters(s, &s->state);
  if (state) {
    state = MakeStateWriters(s, &s->next);
    s->next.generation = 1;
  }
  s->info_writer = s->publisher->create_datawriter_with_profile(info, kServerInfoWriterProfile);
  if (!state || !s->info_writer) {
    *why = "cannot create the status, result and server-info writers (check the profiles)";
    return false;
  }
  s->request_reader = s->subscriber->create_datareader_with_profile(
      request, modeshaper::bus::kRequestReaderProfile, &s->request_listener);
  s->control_reader = s->subscriber->create_datareader_with_profile(
      control, modeshaper::bus::kRequestReaderProfile, &s->control_listener);
  if (!s->request_reader || !s->control_reader) {
    *why = "cannot create the request and control readers (check the profiles)";
    return false;
  }
  return true;
}

}  // namespace

extern "C" {

msb_server* msb_server_new(const msb_server_config* config, char* error, std::size_t error_len) {
  if (config == nullptr || config->server_id == nullptr || config->on_request == nullptr ||
      config->on_control == nullptr) {
    CopyError(error, error_len, "server_id, on_request and on_control are required");
    return nullptr;
  }
  auto s = std::make_unique<msb_server>();
  s->config = *config;
  s->server_id = config->server_id;
  if (!ValidServerId(s->server_id)) {
    CopyError(error, error_len, "server_id '" + s->server_id + "': 1-64 characters of [A-Za-z0-9._-]");
    return nullptr;
  }
  std::string why;
  try {
    if (!Build(s.get(), &why)) {
      s->stopping = true;
      modeshaper::bus::DeleteParticipant(s->participant);
      CopyError(error, error_len, why);
      return nullptr;
    }
  } catch (const std::exception& e) {
    CopyError(error, error_len, std::string("Fast DDS: ") + e.what());
    return nullptr;
  }
  s->config.server_id = nullptr;  // owned copy lives in server_id
  return s.release();
}

int msb_server_publish_status(msb_server* s, const msb_status* st) {
  std::shared_lock<std::shared_mutex> alive(s->entities_mu);
  if (s->deleted) return -1;
  modeshaper::bus::JobStatus m;
  SetId(&m.job_id(), st->job_id);
  m.server_id(s->server_id);
  m.client_id(st->client_id ? st->client_id : "");
  m.state(static_cast<modeshaper::bus::JobState>(st->state));
  m.progress(st->progress);
  m.stage(st->stage ? st->stage : "");
  m.message(st->message ? st->message : "");
  m.seq(++s->status_seq);
  return s->state.status->write(&m) ? 0 : -1;
}

int msb_server_publish_result(msb_server* s, const msb_result* r) {
  std::shared_lock<std::shared_mutex> alive(s->entities_mu);
  if (s->deleted) return -1;
  modeshaper::bus::JobResult m;
  SetId(&m.job_id(), r->job_id);
  m.server_id(s->server_id);
  m.client_id(r->client_id ? r->client_id : "");
  m.outcome(static_cast<modeshaper::bus::Outcome>(r->outcome));
  m.error_code(r->error_code ? r->error_code : "");
  m.error_message(r->error_message ? r->error_message : "");
  m.error_path(r->error_path ? r->error_path : "");
  if (r->result_json != nullptr) m.result_json(std::string(r->result_json, r->result_json_len));
  m.wall_time_s(r->wall_time_s);
  m.from_store(r->from_store != 0);
  // A fresh WriteParams per write: write() fills in the sample's own identity.
  rtps::WriteParams params;
  if (r->related != nullptr && r->related->valid) params.related_sample_identity(UnpackIdentity(*r->related));
  return s->state.result->write(&m, params) ? 0 : -1;
}

int msb_server_publish_info(msb_server* s, const msb_server_info* in) {
  std::shared_lock<std::shared_mutex> alive(s->entities_mu);
  if (s->deleted) return -1;
  std::lock_guard<std::mutex> lock(s->info_mu);
  modeshaper::bus::ServerInfo m;
  m.server_id(s->server_id);
  m.version(in->version ? in->version : "");
  m.engine_version(in->engine_version ? in->engine_version : "");
  m.kinds(in->kinds ? in->kinds : "");
  m.workers(in->workers);
  m.queue_capacity(in->queue_capacity);
  m.queued(in->queued);
  m.running(in->running);
  m.completed(in->completed);
  m.max_request_bytes(in->max_request_bytes);
  return s->info_writer->write(&m) ? 0 : -1;
}

std::int64_t msb_server_rotate_state_writers(msb_server* s) {
  std::unique_lock<std::shared_mutex> lock(s->entities_mu);
  if (s->deleted) return -1;
  try {
    if (s->next.status == nullptr && !MakeStateWriters(s, &s->next)) return -1;
  } catch (const std::exception&) {
    return -1;
  }
  s->next.generation = s->state.generation + 1;
  s->retired.push_back(s->state);
  s->state = s->next;
  s->next = {};
  // Created now, used at the next rotation: by then the readers have matched it. Failing
  // here only means that the next rotation creates its writers itself.
  try {
    if (MakeStateWriters(s, &s->next)) s->next.generation = s->state.generation + 1;
  } catch (const std::exception&) {
    s->next = {};
  }
  return static_cast<std::int64_t>(s->state.generation);
}

int msb_server_release_job(msb_server* s, std::uint64_t generation, const std::uint8_t* job_id) {
  std::shared_lock<std::shared_mutex> alive(s->entities_mu);
  if (s->deleted) return -1;
  const msb_server::StateWriters* w = s->state.generation == generation ? &s->state : nullptr;
  for (const auto& r : s->retired)
    if (r.generation == generation) w = &r;
  if (w == nullptr) return -2;
  // Key-only unregister samples: readers that content-filter on client_id (the SDK's
  // MODESHAPER_CLIENT_ID filter) let them pass, as the payload holds no client_id.
  modeshaper::bus::JobStatus status;
  SetId(&status.job_id(), job_id);
  modeshaper::bus::JobResult result;
  SetId(&result.job_id(), job_id);
  int released = 0;
  if (w->status->unregister_instance(&status, fdds::HANDLE_NIL) == ReturnCode::RETCODE_OK) released |= 1;
  if (w->result->unregister_instance(&result, fdds::HANDLE_NIL) == ReturnCode::RETCODE_OK) released |= 2;
  return released;
}

int msb_server_retire_state_writers(msb_server* s, std::uint64_t generation) {
  std::unique_lock<std::shared_mutex> lock(s->entities_mu);
  if (s->deleted) return -1;
  int deleted = 0;
  auto keep = s->retired.begin();
  for (auto& w : s->retired) {
    if (w.generation <= generation) {
      s->publisher->delete_datawriter(w.status);
      s->publisher->delete_datawriter(w.result);
      ++deleted;
    } else {
      *keep++ = w;
    }
  }
  s->retired.erase(keep, s->retired.end());
  return deleted;
}

int msb_server_matched_clients(msb_server* s) { return s->matched.load(); }

void msb_server_stop(msb_server* s) {
  if (s == nullptr) return;
  s->stopping = true;
  std::unique_lock<std::shared_mutex> lock(s->entities_mu);
  if (s->deleted) return;
  s->deleted = true;
  // Detach the listeners first so that no callback runs into a host that is going away.
  if (s->request_reader) s->request_reader->set_listener(nullptr);
  if (s->control_reader) s->control_reader->set_listener(nullptr);
  if (s->info_writer) {
    modeshaper::bus::ServerInfo key;
    key.server_id(s->server_id);
    s->info_writer->dispose(&key, fdds::HANDLE_NIL);
  }
  modeshaper::bus::DeleteParticipant(s->participant);
  s->participant = nullptr;
}

void msb_server_free(msb_server* s) {
  if (s == nullptr) return;
  msb_server_stop(s);
  delete s;
}

}  // extern "C"
