// The SDK's DDS side: request and control writers, status / result / server-info readers.
#include "modeshaper/sdk/client.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include <unistd.h>

#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/ContentFilteredTopic.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/common/Guid.h>
#include <fastdds/rtps/common/InstanceHandle.h>
#include <fastdds/rtps/common/WriteParams.h>
#include <nlohmann/json.hpp>

#include "modeshaper/job_hash.h"

#include "bus_common.h"
#include "modeshaper_busPubSubTypes.h"

namespace modeshaper::sdk {
namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;
using Clock = std::chrono::steady_clock;

std::string ToHex(const JobId& id) { return bus::JobIdHex(id); }
std::optional<JobId> ParseJobId(const std::string& hex) {
  JobId id{};
  if (!bus::ParseJobId(hex, &id)) return std::nullopt;
  return id;
}
JobId NewJobId() { return bus::RandomJobId(); }

const char* ToString(JobState s) {
  switch (s) {
    case JobState::kUnset: return "unset";
    case JobState::kQueued: return "queued";
    case JobState::kRunning: return "running";
    case JobState::kSucceeded: return "succeeded";
    case JobState::kFailed: return "failed";
    case JobState::kCancelled: return "cancelled";
    case JobState::kTimedOut: return "timed_out";
    case JobState::kRejected: return "rejected";
  }
  return "unset";
}

bool IsFinal(JobState s) { return s != JobState::kUnset && s != JobState::kQueued && s != JobState::kRunning; }

bool ServerInfo::Serves(const std::string& kind) const {
  return std::find(kinds.begin(), kinds.end(), kind) != kinds.end();
}

double ServerInfo::Load() const { return (queued + running) / static_cast<double>(std::max<std::uint32_t>(workers, 1)); }

namespace {

using Prefix = std::array<std::uint8_t, 12>;

Prefix PrefixOf(const rtps::GUID_t& guid) {
  Prefix p{};
  std::copy(std::begin(guid.guidPrefix.value), std::end(guid.guidPrefix.value), p.begin());
  return p;
}

Outcome LocalError(const JobId& id, const std::string& code, const std::string& path, const std::string& message) {
  Outcome o;
  o.job_id = id;
  o.state = JobState::kRejected;
  o.error_code = code;
  o.error_path = path;
  o.error_message = message;
  return o;
}

Outcome FromSample(const bus::JobResult& r) {
  Outcome o;
  std::copy(r.job_id().begin(), r.job_id().end(), o.job_id.begin());
  o.ok = r.outcome() == bus::OUTCOME_OK;
  o.state = o.ok ? JobState::kSucceeded : JobState::kFailed;
  if (!o.ok) {
    if (r.error_code() == "cancelled") o.state = JobState::kCancelled;
    else if (r.error_code() == "timed_out") o.state = JobState::kTimedOut;
    else if (r.result_json().empty()) o.state = JobState::kRejected;
  }
  o.error_code = r.error_code();
  o.error_message = r.error_message();
  o.error_path = r.error_path();
  o.result_json = r.result_json();
  o.server_id = r.server_id();
  o.wall_time_s = r.wall_time_s();
  o.from_store = r.from_store();
  return o;
}

Status FromSample(const bus::JobStatus& s) {
  Status st;
  st.state = static_cast<JobState>(static_cast<int>(s.state()));
  st.progress = s.progress();
  st.stage = s.stage();
  st.message = s.message();
  st.server_id = s.server_id();
  return st;
}

std::string DefaultClientId() {
  const char* user = std::getenv("USER");
  char host[256] = {0};
  gethostname(host, sizeof(host) - 1);
  return std::string(user ? user : "user") + "@" + host + ":" + std::to_string(getpid());
}

}  // namespace

struct Job::Pending {
  std::mutex mu;
  std::promise<Outcome> promise;
  bool done = false;
  Status status;
  ProgressFn progress;
  // What an answer is checked against (`AcceptsAnswer`): the request's sample identity, once
  // written (under mu), and the job text, hashed only for an answer that does not name it.
  rtps::SampleIdentity request;
  std::string job_json;
  std::optional<std::string> job_hash;
};

struct Client::Impl : public fdds::DataReaderListener, public fdds::DataWriterListener {
  ClientOptions options;
  fdds::DomainParticipant* participant = nullptr;
  fdds::DataWriter* request_writer = nullptr;
  fdds::DataWriter* control_writer = nullptr;
  fdds::DataReader* status_reader = nullptr;
  fdds::DataReader* result_reader = nullptr;
  fdds::DataReader* info_reader = nullptr;

  mutable std::mutex mu;
  mutable std::condition_variable cv;
  std::map<JobId, std::weak_ptr<Job::Pending>> pending;
  struct Server {
    ServerInfo info;
    Prefix prefix{};
    bool alive = false;
    // Bumped when this server id is heard from another participant than before: the server
    // restarted (or a second process took its id) before the first one's liveliness ran out.
    std::uint64_t incarnation = 0;
  };
  std::map<std::string, Server> servers;
  std::multiset<Prefix> matched_request_readers;  // by participant
  std::multiset<Prefix> matched_control_readers;  // by participant
  std::mutex release_mu;
  // Request instances to unregister (by Submit's thread), in the order they were answered.
  // An instance is released only once its answer is kReleaseDelay old: Fast DDS 2.9.1 loses
  // track of request changes when a request and its unregister are acknowledged in the same
  // batch (see kReleaseDelay), and the delay makes sure the request was acknowledged first.
  struct Answered {
    bus::JobId id;
    std::chrono::steady_clock::time_point at;
  };
  std::deque<Answered> answered;
  std::size_t submits = 0;           // for the occasional sweep of expired `pending` entries
  // How answers were taken (`AcceptsAnswer`); `Client::answer_checks`.
  std::atomic<std::uint64_t> answers_by_identity{0}, answers_by_hash{0}, answers_without_hash{0},
      answers_refused{0};

  // What the status and result readers received, by job id (for Lookup / LookupStatus). The
  // listeners *take* samples: Fast DDS 2.9 finds not-yet-read samples by walking every
  // instance that holds a sample, so reading (and leaving the samples in the readers) made
  // each reception cost O(jobs ever answered) -- most of the SDK's CPU after a few thousand
  // jobs. Bounded like the readers' histories (their max_instances), oldest dropped first.
  template <typename T>
  struct Seen {
    std::map<JobId, T> by_id;
    std::deque<JobId> order;
    std::size_t limit = 200000;
    void Put(const JobId& id, T value) {
      auto [it, added] = by_id.insert_or_assign(id, std::move(value));
      if (!added) return;
      order.push_back(id);
      while (order.size() > limit) {
        by_id.erase(order.front());
        order.pop_front();
      }
    }
    const T* Get(const JobId& id) const {
      auto it = by_id.find(id);
      return it == by_id.end() ? nullptr : &it->second;
    }
  };
  std::mutex seen_mu;
  std::condition_variable seen_cv;
  Seen<Outcome> results;
  Seen<Status> statuses;

  static std::size_t InstanceLimit(const fdds::DataReader* r) {
    const auto n = r->get_qos().resource_limits().max_instances;
    return n > 0 ? static_cast<std::size_t>(n) : 200000;
  }

  // How old an answer must be before its request instance is unregistered. Fast DDS 2.9.1
  // (StatefulWriter::check_acked_status) notifies acknowledged changes walking the history
  // backwards and keeps an iterator to the next one; the unregister's notification removes all
  // of the instance's changes (DataWriterHistory::remove_instance_changes), so when the request
  // is still there -- both acknowledged in the same batch -- the history shifts under that
  // iterator and the walk goes on from the wrong place: changes are left in the KEEP_ALL
  // history, never notified, for good (and, from reading, one not acknowledged yet may be
  // notified). Every later removal searches the history linearly past these leftovers: the
  // service benchmark's bare pair, which releases its requests the same way, held 65 557
  // changes after 38 000 round trips (none with a 100 ms delay). A request is normally
  // acknowledged within a heartbeat period (10 ms) plus the reader's response delay (5 ms) of
  // reaching the server; 1 s (the writer's max_blocking_time) leaves room for a loaded host's
  // stalls, and the unregister then finds the request gone and removes only itself. It keeps
  // at most (jobs per second x 1 s) answered instances registered, far below the profile's
  // 100 000.
  static constexpr std::chrono::milliseconds kReleaseDelay{1000};

  // Unregisters the answered request instances whose answers are old enough (all of them if
  // `all`, for a write that failed on the writer's instance limit).
  void ReleaseAnswered(bool all = false) {
    std::vector<bus::JobId> ids;
    {
      std::lock_guard<std::mutex> lock(release_mu);
      const auto now = std::chrono::steady_clock::now();
      while (!answered.empty() && (all || now - answered.front().at >= kReleaseDelay)) {
        ids.push_back(answered.front().id);
        answered.pop_front();
      }
    }
    for (const auto& id : ids) {
      bus::JobRequest key;
      key.job_id(id);
      request_writer->unregister_instance(&key, fdds::HANDLE_NIL);
    }
  }

  ~Impl() override {
    if (participant != nullptr) {
      // Requests written but not yet acknowledged by a server (a client that stopped waiting
      // and closes at once) would die with the writer: the server would never run them, and
      // a later lookup or resubmission of the id would find nothing. Bounded wait.
      if (request_writer != nullptr) request_writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2.0));
      for (auto* r : {status_reader, result_reader, info_reader}) {
        if (r) r->set_listener(nullptr);
      }
      bus::DeleteParticipant(participant);
    }
  }

  void Open() {
    std::string why;
    if (!bus::LoadProfiles(options.profiles, &why)) throw std::runtime_error(why);
    participant = bus::CreateParticipant(bus::ResolveDomain(options.domain), "modeshaper-sdk:" + options.client_id, &why);
    if (participant == nullptr) throw std::runtime_error(why);
    auto topic = [&](const char* name, fdds::TopicDataType* t) {
      fdds::TypeSupport ts = bus::RegisterType(participant, t);
      fdds::Topic* created = participant->create_topic(name, ts.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
      if (created == nullptr) throw std::runtime_error(std::string("cannot create topic ") + name);
      return created;
    };
    fdds::Topic* request = topic(bus::kRequestTopic, new bus::JobRequestPubSubType());
    fdds::Topic* control = topic(bus::kControlTopic, new bus::JobControlPubSubType());
    fdds::Topic* status = topic(bus::kStatusTopic, new bus::JobStatusPubSubType());
    fdds::Topic* result = topic(bus::kResultTopic, new bus::JobResultPubSubType());
    fdds::Topic* info = topic(bus::kServerInfoTopic, new bus::ServerInfoPubSubType());
    fdds::TopicDescription* status_src = status;
    fdds::TopicDescription* result_src = result;
    if (options.only_own_jobs) {
      const std::vector<std::string> params{bus::SqlLiteral(options.client_id)};
      const std::string suffix = "/" + bus::JobIdHex(bus::RandomJobId());
      status_src = participant->create_contentfilteredtopic(std::string(bus::kStatusTopic) + suffix, status,
                                                            "client_id = %0", params, bus::kClientFilterClass);
      result_src = participant->create_contentfilteredtopic(std::string(bus::kResultTopic) + suffix, result,
                                                            "client_id = %0", params, bus::kClientFilterClass);
      if (!status_src || !result_src) throw std::runtime_error("cannot create the client_id content filters");
    }
    auto* pub = participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    auto* sub = participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (!pub || !sub) throw std::runtime_error("cannot create publisher / subscriber");
    // Readers first: a result must never arrive before someone listens for it.
    status_reader = sub->create_datareader_with_profile(status_src, bus::kStateReaderProfile, this);
    result_reader = sub->create_datareader_with_profile(result_src, bus::kStateReaderProfile, this);
    info_reader = sub->create_datareader_with_profile(info, bus::kServerInfoReaderProfile, this);
    request_writer = pub->create_datawriter_with_profile(request, bus::kRequestWriterProfile, this);
    control_writer = pub->create_datawriter_with_profile(control, bus::kRequestWriterProfile, this);
    if (!status_reader || !result_reader || !info_reader || !request_writer || !control_writer) {
      throw std::runtime_error("cannot create the SDK's readers and writers (check the Fast DDS profiles)");
    }
    {
      std::lock_guard<std::mutex> lock(seen_mu);
      results.limit = InstanceLimit(result_reader);
      statuses.limit = InstanceLimit(status_reader);
    }
  }

  void on_publication_matched(fdds::DataWriter* writer, const fdds::PublicationMatchedStatus& st) override {
    const rtps::GUID_t guid = rtps::iHandle2GUID(st.last_subscription_handle);
    std::lock_guard<std::mutex> lock(mu);
    // A server is reachable for requests (or cancels) once *this* writer has matched the
    // reader of that server's participant; the two writers match independently. Told apart by
    // topic, not by pointer: a match can be reported inside create_datawriter, before the
    // pointer is stored.
    const bool control = writer->get_topic()->get_name() == bus::kControlTopic;
    auto& matched = control ? matched_control_readers : matched_request_readers;
    if (st.current_count_change > 0) {
      matched.insert(PrefixOf(guid));
    } else if (st.current_count_change < 0) {
      auto it = matched.find(PrefixOf(guid));
      if (it != matched.end()) matched.erase(it);
    }
    cv.notify_all();
  }

  void on_data_available(fdds::DataReader* reader) override {
    if (reader == result_reader) return OnResults();
    if (reader == status_reader) return OnStatuses();
    if (reader == info_reader) return OnServerInfo();
  }

  std::shared_ptr<Job::Pending> Find(const JobId& id) {
    std::lock_guard<std::mutex> lock(mu);
    auto it = pending.find(id);
    return it == pending.end() ? nullptr : it->second.lock();
  }

  static JobId IdOf(const bus::JobId& key) {
    JobId id;
    std::copy(key.begin(), key.end(), id.begin());
    return id;
  }

  void OnResults() {
    bus::JobResult r;
    fdds::SampleInfo info;
    // take, not read: see Seen. What Lookup needs is kept in `results`. The server's bus
    // retention unregisters the jobs of a retired writer generation before deleting it
    // (key-only samples, valid_data false, skipped here): the instance becomes not alive, so
    // the readers recycle it cheaply at their max_instances. A deleted writer alone left its
    // instances alive here, and at that limit every new job cost a linear search
    // (docs/benchmarks.md, "service", writer generations).
    while (result_reader->take_next_sample(&r, &info) == ReturnCode::RETCODE_OK) {
      if (!info.valid_data) continue;
      const JobId id = IdOf(r.job_id());
      auto p = Find(id);
      {
        std::lock_guard<std::mutex> lock(seen_mu);
        results.Put(id, FromSample(r));
      }
      seen_cv.notify_all();
      if (!p) continue;
      std::lock_guard<std::mutex> lock(p->mu);
      if (p->done) continue;
      if (!AcceptsAnswer(*p, info.related_sample_identity, r.result_json())) continue;
      p->done = true;
      // The answer proves the request arrived: its instance is released (so that the request
      // writer's instance limit bounds jobs in flight, not jobs ever sent) by the next
      // Submit, not here. This callback runs on the reception thread that also delivers the
      // server's acknowledgements; an unregister that must wait for one (KEEP_ALL, the
      // instance's sample not yet acknowledged) would block it for max_blocking_time (1 s per
      // answer: the stall the service benchmark saw).
      {
        std::lock_guard<std::mutex> rl(release_mu);
        answered.push_back({r.job_id(), std::chrono::steady_clock::now()});
      }
      Outcome o = FromSample(r);
      p->status.state = o.state;
      p->promise.set_value(std::move(o));
    }
  }

  // Whether a result is the answer to this job, not an earlier job's under the same id (a
  // TRANSIENT_LOCAL answer still on the bus, or republished after a server restart, reaches
  // a client that reuses the id with another spec before the server's conflict does). An
  // answer to this very request (its related_sample_identity) is; any other is when it holds
  // no engine job_hash (the server's own answers: conflict, busy, rejections) or the hash of
  // this job's text. Called under p.mu.
  bool AcceptsAnswer(Job::Pending& p, const rtps::SampleIdentity& related, const std::string& result_json) {
    if (related != rtps::SampleIdentity::unknown() && related == p.request) {
      answers_by_identity.fetch_add(1, std::memory_order_relaxed);
      return true;
    }
    const std::string answer = AnswerJobHash(result_json);
    if (answer.empty()) {
      answers_without_hash.fetch_add(1, std::memory_order_relaxed);
      return true;
    }
    if (!p.job_hash) p.job_hash = ExpectedJobHash(p.job_json);
    if (p.job_hash->empty() || *p.job_hash == answer) {
      answers_by_hash.fetch_add(1, std::memory_order_relaxed);
      return true;
    }
    answers_refused.fetch_add(1, std::memory_order_relaxed);
    return false;
  }

  void OnStatuses() {
    bus::JobStatus s;
    fdds::SampleInfo info;
    while (status_reader->take_next_sample(&s, &info) == ReturnCode::RETCODE_OK) {
      if (!info.valid_data) continue;
      const JobId id = IdOf(s.job_id());
      Status st = FromSample(s);
      {
        std::lock_guard<std::mutex> lock(seen_mu);
        statuses.Put(id, st);
      }
      seen_cv.notify_all();
      auto p = Find(id);
      if (!p) continue;
      ProgressFn cb;
      {
        std::lock_guard<std::mutex> lock(p->mu);
        if (p->done && !IsFinal(st.state)) continue;
        p->status = st;
        cb = p->progress;
      }
      if (cb) cb(st);
    }
  }

  void OnServerInfo() {
    bus::ServerInfo s;
    fdds::SampleInfo info;
    while (info_reader->take_next_sample(&s, &info) == ReturnCode::RETCODE_OK) {
      std::lock_guard<std::mutex> lock(mu);
      if (!info.valid_data) {
        // The instance lost its writer (liveliness or dispose): that server is gone.
        for (auto& [id, srv] : servers) {
          bus::ServerInfo key;
          key.server_id(id);
          if (info_reader->lookup_instance(&key) == info.instance_handle) srv.alive = false;
        }
        cv.notify_all();
        continue;
      }
      Server& srv = servers[s.server_id()];
      srv.alive = info.instance_state == fdds::ALIVE_INSTANCE_STATE;
      const Prefix from = PrefixOf(info.sample_identity.writer_guid());
      if (srv.prefix != Prefix{} && from != srv.prefix) ++srv.incarnation;  // zero: not heard yet
      srv.prefix = from;
      ServerInfo& si = srv.info;
      si.server_id = s.server_id();
      si.version = s.version();
      si.engine_version = s.engine_version();
      si.kinds.clear();
      std::string k;
      for (char c : s.kinds() + ",") {
        if (c == ',') {
          if (!k.empty()) si.kinds.push_back(k);
          k.clear();
        } else {
          k.push_back(c);
        }
      }
      si.workers = s.workers();
      si.queue_capacity = s.queue_capacity();
      si.queued = s.queued();
      si.running = s.running();
      si.completed = s.completed();
      si.max_request_bytes = s.max_request_bytes();
      cv.notify_all();
    }
  }

  void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& st) override {
    if (st.not_alive_count_change <= 0) return;
    const rtps::GUID_t guid = rtps::iHandle2GUID(st.last_publication_handle);
    std::lock_guard<std::mutex> lock(mu);
    for (auto& [id, srv] : servers) {
      if (srv.prefix == PrefixOf(guid)) srv.alive = false;
    }
    cv.notify_all();
  }

  // A live server with `id`, whose request reader the request writer has matched.
  bool Reachable(const std::string& id) const {
    auto it = servers.find(id);
    return it != servers.end() && it->second.alive && matched_request_readers.count(it->second.prefix) > 0;
  }

  std::uint64_t Incarnation(const std::string& id) const {
    std::lock_guard<std::mutex> lock(mu);
    auto it = servers.find(id);
    return it == servers.end() ? 0 : it->second.incarnation;
  }

  // Whether server `id` is another incarnation than `since` and already reachable as such.
  bool RestartedAndReachable(const std::string& id, std::uint64_t since) const {
    std::lock_guard<std::mutex> lock(mu);
    auto it = servers.find(id);
    return it != servers.end() && it->second.incarnation != since && Reachable(id);
  }
};

Client::Client(ClientOptions options) : impl_(std::make_unique<Impl>()) {
  if (options.client_id.empty()) options.client_id = DefaultClientId();
  impl_->options = std::move(options);
  impl_->Open();
}

Client::~Client() = default;

const std::string& Client::client_id() const { return impl_->options.client_id; }

std::vector<ServerInfo> Client::Servers() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  std::vector<ServerInfo> out;
  for (const auto& [id, srv] : impl_->servers) {
    if (srv.alive) out.push_back(srv.info);
  }
  return out;
}

bool Client::WaitForServers(std::size_t count, std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(impl_->mu);
  return impl_->cv.wait_for(lock, timeout, [&] {
    std::size_t n = 0;
    for (const auto& [id, srv] : impl_->servers) n += impl_->Reachable(id) ? 1 : 0;
    return n >= count;
  });
}

namespace {

// One SAX pass that builds nothing and reads the string value of one top-level key of a JSON
// object ("" when that value is not a string; `found` says whether the key was there).
// `stop_at_value`: stop at the key's first value (the rest of the text is not read); else the
// whole text must be valid JSON and a repeated key counts by its last value, as a DOM parse.
struct TopLevelStringSax : nlohmann::json_sax<nlohmann::json> {
  TopLevelStringSax(std::string key, bool stop_at_value) : wanted(std::move(key)), stop(stop_at_value) {}
  const std::string wanted;
  const bool stop;
  int depth = 0;
  bool top_object = false, at_key = false, found = false;
  std::string value;
  bool Value(const string_t* s) {
    if (depth == 1 && at_key) {
      value = s != nullptr ? *s : std::string();
      found = true;
      if (stop) return false;
    }
    if (depth == 1) at_key = false;
    return true;
  }
  bool null() override { return Value(nullptr); }
  bool boolean(bool) override { return Value(nullptr); }
  bool number_integer(number_integer_t) override { return Value(nullptr); }
  bool number_unsigned(number_unsigned_t) override { return Value(nullptr); }
  bool number_float(number_float_t, const string_t&) override { return Value(nullptr); }
  bool string(string_t& s) override { return Value(&s); }
  bool binary(binary_t&) override { return Value(nullptr); }
  bool start_object(std::size_t) override {
    if (depth == 0) top_object = true;
    if (!Value(nullptr)) return false;  // a nested value under the key is not a string
    ++depth;
    return true;
  }
  bool key(string_t& k) override {
    if (depth == 1) at_key = k == wanted;
    return true;
  }
  bool end_object() override {
    --depth;
    return true;
  }
  bool start_array(std::size_t) override {
    if (depth == 0) return false;  // not an object
    if (!Value(nullptr)) return false;
    ++depth;
    return true;
  }
  bool end_array() override {
    --depth;
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override { return false; }
};

}  // namespace

// The engine writes its keys sorted: "job_hash" comes before the result itself.
std::string AnswerJobHash(const std::string& result_json) {
  TopLevelStringSax sax("job_hash", /*stop_at_value=*/true);
  nlohmann::json::sax_parse(result_json, &sax, nlohmann::json::input_format_t::json, /*strict=*/false);
  return sax.top_object && sax.found ? sax.value : std::string();
}

std::string ExpectedJobHash(const std::string& job_json) {
  const nlohmann::json job = nlohmann::json::parse(job_json, nullptr, /*allow_exceptions=*/false);
  if (!job.is_object()) return std::string();
  try {
    return modeshaper::JobHash(job);
  } catch (const std::exception&) {  // e.g. invalid UTF-8 in a string: the engine fails too
    return std::string();
  }
}

AnswerChecks Client::answer_checks() const {
  return {impl_->answers_by_identity.load(), impl_->answers_by_hash.load(), impl_->answers_without_hash.load(),
          impl_->answers_refused.load()};
}

std::string TopLevelKind(const std::string& job_json) {
  // A DOM parse of the whole job was ~5 % of a small job's client CPU.
  TopLevelStringSax sax("kind", /*stop_at_value=*/false);
  const bool ok = nlohmann::json::sax_parse(job_json, &sax, nlohmann::json::input_format_t::json, /*strict=*/true);
  return ok && sax.top_object ? sax.value : std::string();
}

Job Client::Submit(const std::string& job_json, const SubmitOptions& options) {
  Job job;
  job.client_ = this;
  job.id_ = options.job_id.value_or(NewJobId());
  job.pending_ = std::make_shared<Job::Pending>();
  job.pending_->progress = options.progress;
  // Before the write: an answer can arrive before write() returns, and its check needs the text.
  job.pending_->job_json = job_json;
  job.future_ = job.pending_->promise.get_future().share();
  auto fail = [&](const std::string& code, const std::string& path, const std::string& msg) {
    job.pending_->done = true;
    job.pending_->promise.set_value(LocalError(job.id_, code, path, msg));
    return job;
  };
  const std::string kind = TopLevelKind(job_json);
  // Pick (or check) the target among live, matched servers; wait for discovery up to the limit.
  std::string target = options.target;
  {
    std::unique_lock<std::mutex> lock(impl_->mu);
    auto choose = [&]() -> bool {
      if (!target.empty()) return impl_->Reachable(target);
      // The least loaded server that serves the kind; when none does, any server, so that
      // the server (the authority on kinds) answers with its typed unknown_kind error.
      const Impl::Server* best = nullptr;
      bool best_serves = false;
      for (const auto& [id, srv] : impl_->servers) {
        if (!impl_->Reachable(id)) continue;
        const bool serves = !kind.empty() && srv.info.Serves(kind);
        if (best == nullptr || (serves && !best_serves) ||
            (serves == best_serves && srv.info.Load() < best->info.Load())) {
          best = &srv;
          best_serves = serves;
        }
      }
      if (best != nullptr) target = best->info.server_id;
      return best != nullptr;
    };
    if (!impl_->cv.wait_for(lock, impl_->options.discovery_timeout, choose)) {
      if (!options.target.empty()) {
        return fail("unknown_target", "/target",
                    "target = '" + options.target + "': no live server with this id on the domain");
      }
      return fail("no_server", "/target", "no live modeshaper server on the domain");
    }
    impl_->pending[job.id_] = job.pending_;
    if (++impl_->submits % 4096 == 0) {
      // Entries whose Job handles are all gone: nobody can wait for them any more.
      for (auto it = impl_->pending.begin(); it != impl_->pending.end();) {
        it = it->second.expired() ? impl_->pending.erase(it) : std::next(it);
      }
    }
  }
  job.target_ = target;
  bus::JobRequest req;
  std::copy(job.id_.begin(), job.id_.end(), req.job_id().begin());
  req.client_id(impl_->options.client_id);
  req.target(target);
  req.kind(kind);
  req.job_json(job_json);
  req.deadline_s(options.deadline_s);
  // The request goes out first; answered instances are released after it (off the
  // request's path), or before a second attempt when the writer's instance limit was reached.
  rtps::WriteParams params;
  bool written = impl_->request_writer->write(&req, params);
  impl_->ReleaseAnswered();
  if (!written) {
    impl_->ReleaseAnswered(/*all=*/true);
    params = rtps::WriteParams();
    written = impl_->request_writer->write(&req, params);
  }
  if (written) {
    std::lock_guard<std::mutex> lock(job.pending_->mu);
    job.pending_->request = params.sample_identity();
  }
  if (!written) {
    std::lock_guard<std::mutex> lock(impl_->mu);
    impl_->pending.erase(job.id_);
    job.pending_ = std::make_shared<Job::Pending>();
    job.future_ = job.pending_->promise.get_future().share();
    return fail("unavailable", "", "the request could not be written (writer history full?)");
  }
  return job;
}

Outcome Client::Run(const std::string& job_json, SubmitOptions options, std::chrono::milliseconds attempt_timeout,
                    int attempts) {
  if (!options.job_id) options.job_id = NewJobId();
  std::set<std::string> tried;
  Outcome last = LocalError(*options.job_id, "no_server", "/target", "no attempt was made");
  const std::string fixed_target = options.target;
  // Resubmissions to a target that restarted (below), at most: a flapping pair of processes
  // under one server id must not keep a client resubmitting.
  constexpr int kMaxRestartResubmits = 8;
  int restarts = 0;
  for (int attempt = 0; attempt < std::max(attempts, 1); ++attempt) {
    if (fixed_target.empty()) {
      // The least loaded live server not tried yet; when all were tried, any live one.
      options.target.clear();
      double best = 0;
      for (const auto& s : Servers()) {
        if (tried.count(s.server_id) == 0 && (options.target.empty() || s.Load() < best)) {
          options.target = s.server_id;
          best = s.Load();
        }
      }
    }
    // Read before the write when the target is known, so that a restart noticed while the
    // request is written is not missed.
    std::uint64_t incarnation = impl_->Incarnation(options.target);
    Job job = Submit(job_json, options);
    if (options.target.empty()) incarnation = impl_->Incarnation(job.target());
    tried.insert(job.target());
    auto deadline = Clock::now() + attempt_timeout;
    while (true) {
      if (job.future().wait_for(std::chrono::milliseconds(50)) == std::future_status::ready) {
        last = job.future().get();
        // Busy and shut-down servers answer "busy": try elsewhere. Everything else is final.
        if (last.error_code != "busy") return last;
        break;
      }
      if (restarts < kMaxRestartResubmits && impl_->RestartedAndReachable(job.target(), incarnation)) {
        // The target restarted under the same id (a kill -9 and a new process, seen before
        // the dead one's liveliness ran out, so it never looked gone). The dead process may
        // have taken the request with it, unstored; the new one answers a resubmission of the
        // same id from its job store, or runs it, or (recovered from the store and queued)
        // answers when it is done. Resubmitted now, without spending an attempt, instead of
        // waiting out `attempt_timeout` for an answer that may never come.
        ++restarts;
        SubmitOptions again = options;
        again.target = job.target();
        incarnation = impl_->Incarnation(again.target);
        job = Submit(job_json, again);
        deadline = Clock::now() + attempt_timeout;
        continue;
      }
      bool alive = false;
      for (const auto& s : Servers()) alive = alive || s.server_id == job.target();
      if (!alive || Clock::now() >= deadline) {
        last = LocalError(job.id(), "timeout", "", "no answer from server '" + job.target() + "'");
        break;
      }
    }
    if (!fixed_target.empty()) options.target = fixed_target;
  }
  return last;
}

bool Client::Cancel(const JobId& id, const std::string& target, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  {
    // A cancel written before the server's control reader is matched would be dropped
    // (volatile durability): wait for the match with that server's participant first.
    std::unique_lock<std::mutex> lock(impl_->mu);
    const bool matched = impl_->cv.wait_until(lock, deadline, [&] {
      auto it = impl_->servers.find(target);
      return it != impl_->servers.end() && it->second.alive &&
             impl_->matched_control_readers.count(it->second.prefix) > 0;
    });
    if (!matched) return false;
  }
  bus::JobControl c;
  std::copy(id.begin(), id.end(), c.job_id().begin());
  c.client_id(impl_->options.client_id);
  c.target(target);
  c.action(bus::JOB_ACTION_CANCEL);
  if (!impl_->control_writer->write(&c)) return false;
  // Delivered means acknowledged by the matched readers (reliable), not merely written.
  const auto left = std::chrono::duration<double>(std::max(deadline - Clock::now(), Clock::duration::zero()));
  const eprosima::fastrtps::Duration_t max_wait(left.count());
  return impl_->control_writer->wait_for_acknowledgments(&c, fdds::HANDLE_NIL, max_wait) == ReturnCode::RETCODE_OK;
}

std::optional<Outcome> Client::Lookup(const JobId& id, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(impl_->seen_mu);
  const Outcome* o = nullptr;
  impl_->seen_cv.wait_for(lock, timeout, [&] { return (o = impl_->results.Get(id)) != nullptr; });
  if (o == nullptr) return std::nullopt;
  return *o;
}

std::optional<Status> Client::LookupStatus(const JobId& id, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(impl_->seen_mu);
  const Status* st = nullptr;
  const Outcome* o = nullptr;
  impl_->seen_cv.wait_for(lock, timeout, [&] {
    o = impl_->results.Get(id);
    st = impl_->statuses.Get(id);
    return o != nullptr || st != nullptr;
  });
  // A result is the job's final state: newer than any status, and the only word on a job that
  // ended before the server's status delay (it then publishes no status).
  if (o != nullptr) return Status{o->state, 1.0, "", o->error_message, o->server_id};
  if (st == nullptr) return std::nullopt;
  return *st;
}

Outcome Job::Wait(std::chrono::milliseconds timeout) const {
  if (future_.wait_for(timeout) == std::future_status::ready) return future_.get();
  return LocalError(id_, "timeout", "", "no answer within " + std::to_string(timeout.count()) + " ms");
}

Status Job::status() const {
  std::lock_guard<std::mutex> lock(pending_->mu);
  return pending_->status;
}

bool Job::Cancel(std::chrono::milliseconds timeout) const {
  return client_ != nullptr && client_->Cancel(id_, target_, timeout);
}

}  // namespace modeshaper::sdk
