// The `realize` job kind: target A~ + physical model + bounds -> parameters and gains.
#include <limits>

#include "core/kinds.h"
#include "modeshaper/realize/realize.h"

namespace modeshaper::internal {
namespace {

using realize::Objective;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDefaultSpan = 10.0;  // default physical bounds: base / 10 .. base * 10

struct Parsed {
  models::ModelInstance model;
  realize::RealizeProblem problem;
  realize::RealizeOptions options;
};

double Bound(const Reader& b, double fallback) {
  if (b.json().is_null()) return fallback;
  const double v = b.Number();
  if (!std::isfinite(v)) b.Fail("must be finite or null (no bound)", ErrorCode::kNonFinite);
  return v;
}

Parsed Read(const Reader& spec) {
  spec.OnlyKeys({"model", "a_tilde", "objective", "bounds", "tolerance", "max_iterations"});
  Parsed p;
  p.model = models::ReadModel(spec.At("model"));
  const models::PlantModel& m = *p.model.model;
  const int n = m.states(), np = m.parameter_count();
  Reader t = spec.At("a_tilde");
  p.problem.target = t.Matrix();
  if (p.problem.target.rows() != n || p.problem.target.cols() != n)
    t.Fail("must be N x N = " + std::to_string(n) + " x " + std::to_string(n) + " for this model, got " +
           std::to_string(p.problem.target.rows()) + " x " + std::to_string(p.problem.target.cols()));
  if (!p.problem.target.allFinite()) t.Fail("not finite", ErrorCode::kNonFinite);
  const std::string obj = spec.String("objective", "least_gain_effort");
  if (obj == "least_gain_effort") p.problem.objective = Objective::kLeastGainEffort;
  else if (obj == "least_change") p.problem.objective = Objective::kLeastChange;
  else spec.At("objective").Fail("= '" + obj + "': must be 'least_gain_effort' or 'least_change'");
  p.problem.model = p.model.model.get();
  p.problem.base = p.model.parameters;
  p.problem.lower.resize(np);
  p.problem.upper.resize(np);
  for (int i = 0; i < np; ++i) {
    const auto& info = m.parameters()[static_cast<std::size_t>(i)];
    const double base = p.problem.base(i);
    const bool physical = info.kind == models::ParameterKind::kPhysical;
    p.problem.lower(i) = physical && base > 0 ? std::max(info.lower, base / kDefaultSpan) : info.lower;
    p.problem.upper(i) = physical && base > 0 ? std::min(info.upper, base * kDefaultSpan) : info.upper;
  }
  if (auto b = spec.Find("bounds")) {
    if (!b->json().is_object()) b->Fail("expected an object of name: [lower, upper]");
    for (auto it = b->json().begin(); it != b->json().end(); ++it) {
      Reader e = b->At(it.key());
      const int idx = m.IndexOf(it.key());
      if (idx < 0) e.Fail("unknown parameter '" + it.key() + "' for model " + m.type());
      if (e.Size() != 2) e.Fail("expected [lower, upper] (null for none)");
      const auto& info = m.parameters()[static_cast<std::size_t>(idx)];
      const double lo = Bound(e.At(std::size_t{0}), -kInf), hi = Bound(e.At(std::size_t{1}), kInf);
      if (!(lo <= hi)) e.Fail("lower " + std::to_string(lo) + " > upper " + std::to_string(hi));
      if (lo < info.lower || (info.kind == models::ParameterKind::kPhysical && info.lower == 0.0 && lo <= 0.0))
        e.At(std::size_t{0}).Fail("= " + std::to_string(lo) + ": " + info.description + " must stay > " + std::to_string(info.lower));
      p.problem.lower(idx) = lo;
      p.problem.upper(idx) = hi;
    }
  }
  p.options.tolerance = spec.Number("tolerance", p.options.tolerance);
  if (!(p.options.tolerance > 0)) spec.At("tolerance").Fail("must be > 0");
  p.options.max_iterations = static_cast<int>(spec.IntegerIn("max_iterations", 1, 100000, p.options.max_iterations));
  return p;
}

Json ResultJson(const Parsed& p, const realize::RealizeReport& r) {
  const models::PlantModel& m = *p.model.model;
  Json active = Json::array();
  for (const auto& a : r.active) {
    const auto& info = m.parameters()[static_cast<std::size_t>(a.parameter)];
    active.push_back({{"parameter", info.name},
                      {"bound", a.upper ? "upper" : "lower"},
                      {"value", r.parameters(a.parameter)}});
  }
  Json mismatched = Json::array();
  for (int e : r.mismatched_fixed_entries) mismatched.push_back({e / m.states() + 1, e % m.states() + 1});
  Json design = models::ModelJson(m, r.parameters);
  design["structure"] = models::ModelStructureJson(m, r.parameters);
  Json gains = Json::array();
  for (int i = m.physical_count(); i < m.parameter_count(); ++i) gains.push_back(r.parameters(i));
  return {{"status", ToString(r.status)},
          {"message", r.message},
          {"objective", p.problem.objective == Objective::kLeastGainEffort ? "least_gain_effort" : "least_change"},
          {"objective_value", r.objective},
          {"gain_effort", r.gain_effort},
          {"residual", r.residual},
          {"tolerance", p.options.tolerance},
          {"design", design},
          {"gains", gains},
          {"active_bounds", active},
          {"mismatched_fixed_entries", mismatched},
          {"solver", {{"backend", "ipopt"}, {"status", r.ipopt_status}}}};
}

}  // namespace

JobKind RealizeKind() {
  JobKind k;
  k.name = "realize";
  k.summary = "target A~ + physical model with bounds -> parameters and gains reproducing it (least gain effort or least change)";
  k.validate = [](const Reader& spec) { Read(spec); };
  k.run = [](const Reader& spec, JobContext& ctx) {
    Parsed p = Read(spec);
    ctx.Progress(0.1, "ipopt");
    return ResultJson(p, realize::Realize(p.problem, p.options));
  };
  return k;
}

}  // namespace modeshaper::internal
