#pragma once
// Talking to simulated plants (service/plant): send a design and start / stop / reset
// commands, and watch the plant states they publish.
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace modeshaper::sdk {

struct PlantState {
  std::string plant_id;
  std::uint64_t sequence = 0;
  double time = 0;
  std::vector<double> state;
  std::vector<double> input;
  std::string model;
  bool running = false;
};

enum class PlantAction { kLoad = 1, kStart = 2, kStop = 3, kReset = 4 };

struct PlantOptions {
  int domain = -1;
  std::string profiles;
  std::string plant_id = "plant";
};

class PlantLink {
 public:
  // Throws std::runtime_error when the DDS participant cannot be created.
  explicit PlantLink(PlantOptions options);
  ~PlantLink();
  PlantLink(const PlantLink&) = delete;
  PlantLink& operator=(const PlantLink&) = delete;

  // Waits until the plant's command reader is matched; false on timeout.
  bool WaitForPlant(std::chrono::milliseconds timeout);
  // design_json: a design document or a job result (see docs/service.md); empty except for kLoad.
  // True when every matched plant acknowledged the command within `timeout`.
  bool Send(PlantAction action, const std::string& design_json = "",
            std::chrono::milliseconds timeout = std::chrono::seconds(5));
  // Calls `on_state` for each state received (on a DDS thread) until it returns false.
  void Watch(std::function<bool(const PlantState&)> on_state);
  void StopWatching();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace modeshaper::sdk
