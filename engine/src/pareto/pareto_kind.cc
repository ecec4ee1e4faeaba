// The `pareto` job kind: J1-J2 fronts per actuator set (thesis app. F, figs. 37-38).
#include <cmath>
#include <sstream>

#include "core/kinds.h"
#include "modeshaper/optimize/spec.h"
#include "modeshaper/pareto/pareto.h"

namespace modeshaper::internal {
namespace {

struct ParetoSpec {
  std::vector<Json> optimize_specs;       // one per actuator set (the model's own when none)
  std::vector<Json> actuated;             // the set of each front, as given
  pareto::SweepOptions sweep;
};

std::vector<double> ReadPhis(const Reader& r) {
  std::vector<double> phis;
  if (r.json().is_array()) {
    phis = r.Numbers();
  } else {
    r.OnlyKeys({"from", "to", "points"});
    const double from = r.Number("from"), to = r.Number("to");
    const long long n = r.IntegerIn("points", 2, 1000);
    for (long long k = 0; k < n; ++k) phis.push_back(from + (to - from) * double(k) / double(n - 1));
  }
  if (phis.empty()) r.Fail("must give at least one bound on J2");
  if (phis.size() > 1000) r.Fail("at most 1000 points", ErrorCode::kTooLarge);
  return phis;
}

ParetoSpec ReadSpec(const Reader& spec) {
  spec.OnlyKeys({"optimize", "actuator_sets", "phi", "first_random_starts", "restarts_per_point", "warm_start"});
  ParetoSpec s;
  const Reader base = spec.At("optimize");
  if (!base.json().is_object()) base.Fail("expected an optimize spec object");
  s.sweep.phis = ReadPhis(spec.At("phi"));
  s.sweep.first_random_starts = static_cast<int>(spec.IntegerIn("first_random_starts", 1, 100000, 8));
  s.sweep.restarts_per_point = static_cast<int>(spec.IntegerIn("restarts_per_point", 0, 100000, 0));
  s.sweep.warm_start = spec.Bool("warm_start", true);
  auto sets = spec.Find("actuator_sets");
  if (!sets) {
    s.optimize_specs.push_back(base.json());
    s.actuated.push_back(base.json().contains("model") ? base.json()["model"].value("actuated", Json()) : Json());
    return s;
  }
  if (sets->Size() == 0) sets->Fail("must list at least one actuator set");
  for (std::size_t k = 0; k < sets->Size(); ++k) {
    Reader set = sets->At(k);
    set.Size();  // an array (may be empty: no actuator)
    Json copy = base.json();
    if (!copy.contains("model") || !copy["model"].is_object()) base.At("model");
    copy["model"]["actuated"] = set.json();
    s.optimize_specs.push_back(std::move(copy));
    s.actuated.push_back(set.json());
  }
  return s;
}

// Parses one front's optimize spec; errors name /spec/optimize/... (or the actuator set).
optimize::OptimizeSpec ReadFront(const Reader& spec, const ParetoSpec& s, std::size_t k) {
  try {
    return optimize::ReadOptimizeSpec(Reader(s.optimize_specs[k], spec.path() + "/optimize"));
  } catch (const JobError& e) {
    if (spec.Has("actuator_sets") && e.error().path.find("/model/actuated") != std::string::npos) {
      throw JobError(e.error().code, spec.path() + "/actuator_sets/" + std::to_string(k),
                     spec.path() + "/actuator_sets/" + std::to_string(k) + ": " + e.error().message);
    }
    throw;
  }
}

Json Real(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json PointJson(const optimize::OptimizeProblem& p, const pareto::FrontPoint& pt) {
  Json params = Json::object();
  for (int idx : p.design) params[p.model->parameters()[static_cast<std::size_t>(idx)].name] = pt.best.parameters(idx);
  return {{"phi", pt.phi},
          {"j1", Real(pt.best.figures.j_comp)},
          {"j2", Real(pt.best.figures.max_unspecified_real)},
          {"phi_met", pt.best.figures.phi_met},
          {"status", std::string(ToString(pt.best.status))},
          {"dominated", pt.dominated},
          {"starts", pt.starts},
          {"parameters", params}};
}

std::string Num(double v) {
  std::ostringstream s;
  s.precision(4);
  s << v;
  return s.str();
}

}  // namespace

JobKind ParetoKind() {
  JobKind k;
  k.name = "pareto";
  k.summary = "J1 (eigenstate error) vs J2 (max Re of unspecified eigenvalues) fronts per actuator set (app. F)";
  k.validate = [](const Reader& spec) {
    const ParetoSpec s = ReadSpec(spec);
    for (std::size_t f = 0; f < s.optimize_specs.size(); ++f) ReadFront(spec, s, f);
  };
  k.run = [](const Reader& spec, JobContext& ctx) {
    const ParetoSpec s = ReadSpec(spec);
    Json fronts = Json::array(), summary = Json::array();
    std::string formulation, backend_name;
    for (std::size_t f = 0; f < s.optimize_specs.size(); ++f) {
      const optimize::OptimizeSpec os = ReadFront(spec, s, f);
      formulation = std::string(optimize::ToString(os.problem.formulation));
      backend_name = std::string(optimize::ToString(os.backend));
      const auto backend = optimize::MakeBackend(os.backend);
      ctx.Progress(double(f) / double(s.optimize_specs.size()), "front " + std::to_string(f + 1));
      std::vector<pareto::FrontPoint> front = pareto::Sweep(os.problem, *backend, os.solver, s.sweep,
                                                            ctx.options().seed, ctx.options().threads, ctx);
      Json points = Json::array();
      double best_j1 = INFINITY, best_j2 = 0;
      for (const auto& pt : front) {
        points.push_back(PointJson(os.problem, pt));
        if (pt.best.figures.phi_met && pt.best.figures.j_comp < best_j1) {
          best_j1 = pt.best.figures.j_comp;
          best_j2 = pt.best.figures.max_unspecified_real;
        }
      }
      fronts.push_back({{"actuated", s.actuated[f]}, {"inputs", os.problem.model->inputs()}, {"points", points}});
      summary.push_back("inputs " + s.actuated[f].dump() + ": " + std::to_string(front.size()) + " points, least J1 " +
                        (std::isfinite(best_j1) ? Num(best_j1) : std::string("- (no point met its bound)")) +
                        " at J2 = " + Num(best_j2) + "; J1 " + Num(front.back().best.figures.j_comp) +
                        " at the tightest bound " + Num(front.back().phi));
    }
    return Json{{"formulation", formulation}, {"backend", backend_name}, {"fronts", fronts}, {"summary", summary}};
  };
  return k;
}

}  // namespace modeshaper::internal
