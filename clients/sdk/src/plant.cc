#include "modeshaper/sdk/plant.h"

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <stdexcept>

#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "bus_common.h"
#include "modeshaper_busPubSubTypes.h"

namespace modeshaper::sdk {
namespace fdds = eprosima::fastdds::dds;
using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;

struct PlantLink::Impl : public fdds::DataReaderListener, public fdds::DataWriterListener {
  PlantOptions options;
  fdds::DomainParticipant* participant = nullptr;
  fdds::Subscriber* subscriber = nullptr;
  fdds::Topic* state_topic = nullptr;
  fdds::DataWriter* command_writer = nullptr;
  fdds::DataReader* state_reader = nullptr;
  std::mutex mu;
  std::condition_variable cv;
  int matched = 0;
  std::uint64_t seq = 0;
  std::function<bool(const PlantState&)> on_state;
  std::atomic<bool> watching{false};

  ~Impl() override {
    if (state_reader) state_reader->set_listener(nullptr);
    bus::DeleteParticipant(participant);
  }

  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& st) override {
    std::lock_guard<std::mutex> lock(mu);
    matched = st.current_count;
    cv.notify_all();
  }

  void on_data_available(fdds::DataReader* reader) override {
    bus::PlantState s;
    fdds::SampleInfo info;
    while (reader->take_next_sample(&s, &info) == ReturnCode::RETCODE_OK) {
      if (!info.valid_data || !watching.load() || s.plant_id() != options.plant_id) continue;
      PlantState p{s.plant_id(), s.seq(), s.time(), s.state(), s.input(), s.model(), s.running()};
      if (!on_state(p)) {
        watching = false;
        std::lock_guard<std::mutex> lock(mu);
        cv.notify_all();
      }
    }
  }
};

PlantLink::PlantLink(PlantOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  std::string why;
  if (!bus::LoadProfiles(impl_->options.profiles, &why)) throw std::runtime_error(why);
  auto* p = bus::CreateParticipant(bus::ResolveDomain(impl_->options.domain), "modeshaper-plant-link", &why);
  if (p == nullptr) throw std::runtime_error(why);
  impl_->participant = p;
  fdds::TypeSupport cmd = bus::RegisterType(p, new bus::PlantCommandPubSubType());
  fdds::TypeSupport st = bus::RegisterType(p, new bus::PlantStatePubSubType());
  auto* cmd_topic = p->create_topic(bus::kPlantCommandTopic, cmd.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  impl_->state_topic = p->create_topic(bus::kPlantStateTopic, st.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  auto* pub = p->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  impl_->subscriber = p->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!cmd_topic || !impl_->state_topic || !pub || !impl_->subscriber) throw std::runtime_error("cannot create plant topics");
  impl_->command_writer = pub->create_datawriter_with_profile(cmd_topic, bus::kPlantCommandWriterProfile, impl_.get());
  if (!impl_->command_writer) throw std::runtime_error("cannot create the plant command writer");
}

PlantLink::~PlantLink() = default;

bool PlantLink::WaitForPlant(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(impl_->mu);
  return impl_->cv.wait_for(lock, timeout, [&] { return impl_->matched > 0; });
}

bool PlantLink::Send(PlantAction action, const std::string& design_json, std::chrono::milliseconds timeout) {
  bus::PlantCommand c;
  c.plant_id(impl_->options.plant_id);
  c.action(static_cast<bus::PlantAction>(static_cast<int>(action)));
  c.design_json(design_json);
  c.seq(++impl_->seq);
  if (!impl_->command_writer->write(&c)) return false;
  // Sent means acknowledged by every matched plant (reliable): a process that exits right
  // after writing would otherwise drop a command the plant's reader had not matched yet.
  const eprosima::fastrtps::Duration_t max_wait(std::chrono::duration<double>(timeout).count());
  return impl_->command_writer->wait_for_acknowledgments(max_wait) == ReturnCode::RETCODE_OK;
}

void PlantLink::Watch(std::function<bool(const PlantState&)> on_state) {
  impl_->on_state = std::move(on_state);
  impl_->watching = true;
  if (impl_->state_reader == nullptr) {
    impl_->state_reader = impl_->subscriber->create_datareader_with_profile(
        impl_->state_topic, bus::kPlantStateReaderProfile, impl_.get());
    if (!impl_->state_reader) throw std::runtime_error("cannot create the plant state reader");
  }
}

void PlantLink::StopWatching() { impl_->watching = false; }

}  // namespace modeshaper::sdk
