// The `simulate` job kind: the exact LTI response of a design to a sum of sinusoids.
#include "core/kinds.h"
#include "modeshaper/models/plant_model.h"
#include "sim/sim_json.h"

namespace modeshaper::internal {
namespace {

struct System {
  Eigen::MatrixXd a, b;
  Json model;  // the design, when it came from a plant model
};

System ReadSystem(const Reader& spec) {
  if (spec.Has("system") == spec.Has("model")) spec.Fail("give exactly one of 'system' or 'model'");
  System s;
  if (auto sys = spec.Find("system")) {
    sys->OnlyKeys({"a", "b"});
    s.a = sys->At("a").Matrix();
    if (s.a.rows() != s.a.cols() || s.a.rows() == 0) sys->At("a").Fail("must be square and non-empty");
    if (s.a.rows() > 2000) sys->At("a").Fail("at most 2000 states", ErrorCode::kTooLarge);
    s.b = sys->Find("b") ? sys->At("b").Matrix() : Eigen::MatrixXd::Zero(s.a.rows(), 0);
    if (s.b.rows() != s.a.rows()) sys->At("b").Fail("must have " + std::to_string(s.a.rows()) + " rows");
    return s;
  }
  models::ModelInstance m = models::ReadModel(spec.At("model"));
  s.a = m.model->ClosedLoop(m.parameters);
  s.b = m.model->InputMatrix(m.parameters);
  s.model = models::ModelJson(*m.model, m.parameters);
  s.model["structure"] = models::ModelStructureJson(*m.model, m.parameters);
  return s;
}

struct Run {
  System sys;
  sim::SinusoidalInput u;
  Eigen::VectorXd z0;
  double duration = 0, rate = 0;
  sim::ResponseOptions response;
  std::optional<sim::Reference> reference;
};

Run ReadRun(const Reader& spec) {
  spec.OnlyKeys({"system", "model", "forcing", "initial_state", "duration", "sample_rate", "reference",
                 "period", "settling_tolerance", "max_output_samples"});
  Run r;
  r.sys = ReadSystem(spec);
  const Eigen::Index n = r.sys.a.rows();
  if (auto f = spec.Find("forcing")) r.u = sim::ReadSinusoids(*f, r.sys.b.cols());
  r.z0 = Eigen::VectorXd::Zero(n);
  if (auto z = spec.Find("initial_state")) {
    r.z0 = z->Vector();
    if (r.z0.size() != n) z->Fail("has " + std::to_string(r.z0.size()) + " entries, the system has " + std::to_string(n) + " states");
  }
  r.duration = spec.Positive("duration");
  r.rate = spec.Positive("sample_rate");
  if (r.duration * r.rate > 5e6) spec.At("sample_rate").Fail("duration * sample_rate must be <= 5e6 samples", ErrorCode::kTooLarge);
  r.response = sim::ReadResponseOptions(spec);
  r.response.period = spec.Number("period", 0.0);
  if (r.response.period < 0) spec.At("period").Fail("must be > 0");
  if (auto ref = spec.Find("reference")) r.reference = sim::ReadReference(*ref, n);
  return r;
}

}  // namespace

JobKind SimulateKind() {
  JobKind k;
  k.name = "simulate";
  k.summary = "exact LTI response of a design to a sum of sinusoids (figs. 20-21, 26-27)";
  k.validate = [](const Reader& spec) { ReadRun(spec); };
  k.run = [](const Reader& spec, JobContext& ctx) {
    Run r = ReadRun(spec);
    // A forcing frequency on an eigenvalue has no periodic steady state: name the sinusoid.
    sim::SteadyStatePhasors(r.sys.a, r.sys.b, r.u, spec.path() + "/forcing");
    const sim::Reference* ref = r.reference ? &*r.reference : nullptr;
    const sim::Sampling sampling = sim::SamplingFor(r.response, ref, r.duration, r.rate);
    sim::LtiResponse resp = sim::SimulateLti(r.sys.a, r.sys.b, r.u, r.z0, r.duration, r.rate, &ctx, sampling);
    Json out = sim::ResponseJson(resp, r.response, ref);
    out["states"] = r.sys.a.rows();
    out["inputs"] = r.sys.b.cols();
    out["forcing"] = sim::SinusoidsJson(r.u);
    if (!r.sys.model.is_null()) out["model"] = r.sys.model;
    return out;
  };
  return k;
}

}  // namespace modeshaper::internal
