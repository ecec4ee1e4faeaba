#pragma once
// Typed helpers that build job documents for each job kind the engine serves. They produce the
// JSON the schemas in schemas/ describe; the server (the engine) still validates every field.
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace modeshaper::sdk::spec {

using Json = nlohmann::json;

struct JobOptions {
  std::optional<int> threads;
  std::optional<unsigned long long> seed;
  std::optional<double> time_limit_s;
};

// {"kind": kind, "spec": spec, "options": {...}} as text.
std::string Job(const std::string& kind, const Json& spec, const JobOptions& options = {});

// specify (ch. IV): one periodic trajectory per state.
struct Trajectory {
  std::string name;
  std::string waveform = "sine";  // sine, square, pulse
  double amplitude = 1.0;
  double duty = 0.5;
  double phase = 0.0;
};
struct SpecifySimulation {
  double duration = 0;            // 0: no simulation block
  double sample_rate = 20.0;
  std::string forcing = "exact";  // exact (eq. 52) or approximate (eq. 55)
  std::string initial_state = "rest";
};
Json Specify(double period, int harmonics, double damping_ratio, const std::vector<Trajectory>& trajectories,
             const SpecifySimulation& simulation = {});

// simulate: the response of dz/dt = A z + B u to a sum of sinusoids.
struct Sinusoid {
  double omega = 0;
  std::vector<double> amplitude;  // one per input
  std::vector<double> phase;
};
Json Matrix(int rows, int cols, const std::vector<double>& row_major);
Json Simulate(const Json& a, const Json& b, const std::vector<Sinusoid>& forcing, double duration, double sample_rate);
Json SimulateModel(const Json& model, const std::vector<Sinusoid>& forcing, double duration, double sample_rate);

}  // namespace modeshaper::sdk::spec
