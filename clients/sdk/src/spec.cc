#include "modeshaper/sdk/spec.h"

namespace modeshaper::sdk::spec {

std::string Job(const std::string& kind, const Json& spec, const JobOptions& options) {
  Json job = {{"kind", kind}, {"spec", spec}};
  Json opts = Json::object();
  if (options.threads) opts["threads"] = *options.threads;
  if (options.seed) opts["seed"] = *options.seed;
  if (options.time_limit_s) opts["time_limit_s"] = *options.time_limit_s;
  if (!opts.empty()) job["options"] = opts;
  return job.dump();
}

Json Specify(double period, int harmonics, double damping_ratio, const std::vector<Trajectory>& trajectories,
             const SpecifySimulation& simulation) {
  Json traj = Json::array();
  for (const auto& t : trajectories) {
    Json j = {{"name", t.name}, {"waveform", t.waveform}, {"amplitude", t.amplitude}, {"phase", t.phase}};
    if (t.waveform != "sine") j["duty"] = t.duty;
    traj.push_back(j);
  }
  Json spec = {{"period", period}, {"harmonics", harmonics}, {"damping_ratio", damping_ratio}, {"trajectories", traj}};
  if (simulation.duration > 0) {
    spec["simulate"] = {{"duration", simulation.duration},
                        {"sample_rate", simulation.sample_rate},
                        {"forcing", simulation.forcing},
                        {"initial_state", simulation.initial_state}};
  }
  return spec;
}

Json Matrix(int rows, int cols, const std::vector<double>& row_major) {
  return {{"rows", rows}, {"cols", cols}, {"data", row_major}};
}

namespace {
Json Forcing(const std::vector<Sinusoid>& forcing) {
  Json f = Json::array();
  for (const auto& s : forcing) {
    Json j = {{"omega", s.omega}, {"amplitude", s.amplitude}};
    if (!s.phase.empty()) j["phase"] = s.phase;
    f.push_back(j);
  }
  return f;
}
}  // namespace

Json Simulate(const Json& a, const Json& b, const std::vector<Sinusoid>& forcing, double duration, double sample_rate) {
  return {{"system", {{"a", a}, {"b", b}}}, {"forcing", Forcing(forcing)}, {"duration", duration}, {"sample_rate", sample_rate}};
}

Json SimulateModel(const Json& model, const std::vector<Sinusoid>& forcing, double duration, double sample_rate) {
  return {{"model", model}, {"forcing", Forcing(forcing)}, {"duration", duration}, {"sample_rate", sample_rate}};
}

}  // namespace modeshaper::sdk::spec
