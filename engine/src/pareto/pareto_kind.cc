// The `pareto` job kind: J1-J2 fronts per actuator set (thesis app. F, figs. 37-38).
#include <algorithm>
#include <cmath>
#include <set>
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
  bool nested_warm_start = true;
  struct GivenSeed {
    std::size_t front = 0;
    double phi = 0;
    Json parameters;
    std::string path;
  };
  std::vector<GivenSeed> seeds;  // designs to start from (e.g. another run's front), by name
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
  spec.OnlyKeys({"optimize", "actuator_sets", "phi", "first_random_starts", "restarts_per_point", "warm_start",
                 "backward_pass", "nested_warm_start", "polish_rounds", "seeds"});
  ParetoSpec s;
  const Reader base = spec.At("optimize");
  if (!base.json().is_object()) base.Fail("expected an optimize spec object");
  s.sweep.phis = ReadPhis(spec.At("phi"));
  s.sweep.first_random_starts = static_cast<int>(spec.IntegerIn("first_random_starts", 1, 100000, 8));
  s.sweep.restarts_per_point = static_cast<int>(spec.IntegerIn("restarts_per_point", 0, 100000, 0));
  s.sweep.warm_start = spec.Bool("warm_start", true);
  s.sweep.backward_pass = spec.Bool("backward_pass", true);
  s.sweep.polish_rounds = static_cast<int>(spec.IntegerIn("polish_rounds", 0, 100, 0));
  s.nested_warm_start = spec.Bool("nested_warm_start", true);
  auto sets = spec.Find("actuator_sets");
  if (!sets) {
    s.optimize_specs.push_back(base.json());
    s.actuated.push_back(base.json().contains("model") ? base.json()["model"].value("actuated", Json()) : Json());
  } else {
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
  }
  if (auto seeds = spec.Find("seeds")) {
    for (std::size_t k = 0; k < seeds->Size(); ++k) {
      const Reader e = seeds->At(k);
      e.OnlyKeys({"front", "phi", "parameters"});
      ParetoSpec::GivenSeed g;
      g.front = static_cast<std::size_t>(e.IntegerIn("front", 0, static_cast<long long>(s.optimize_specs.size()) - 1, 0));
      g.phi = e.Number("phi");
      bool swept = false;
      for (double phi : s.sweep.phis) swept = swept || std::abs(phi - g.phi) <= 1e-12 * (1 + std::abs(phi));
      if (!swept) e.At("phi").Fail("not one of the bounds in /spec/phi");
      const Reader params = e.At("parameters");
      if (!params.json().is_object()) params.Fail("expected an object of name: value");
      g.parameters = params.json();
      g.path = params.path();
      s.seeds.push_back(std::move(g));
    }
  }
  return s;
}

// Parses one front's optimize spec; errors name /spec/optimize/... (or the actuator set).
optimize::OptimizeSpec ReadFront(const Reader& spec, const ParetoSpec& s, std::size_t k);

// A given seed as a full parameter vector of its front's model (read as an optimize warm start,
// so unknown names and values outside the bounds are the same typed errors, at the seed's path).
pareto::Seed ReadSeed(const ParetoSpec& s, const ParetoSpec::GivenSeed& g) {
  Json copy = s.optimize_specs[g.front];
  copy["starts"] = {{"points", Json::array({g.parameters})}};
  const std::string at = "/starts/points/0";
  try {
    const optimize::OptimizeSpec os = optimize::ReadOptimizeSpec(Reader(copy, "/seed"));
    return {g.phi, os.study.starts.at(0)};
  } catch (const JobError& e) {
    std::string path = e.error().path, message = e.error().message;
    const std::string prefix = "/seed" + at;
    if (path.rfind(prefix, 0) != 0) throw;
    auto fix = [&](std::string t) {
      for (std::size_t i; (i = t.find(prefix)) != std::string::npos;) t.replace(i, prefix.size(), g.path);
      return t;
    };
    throw JobError(e.error().code, fix(path), fix(message));
  }
}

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

// Set a is contained in set b (both JSON arrays of integers; a null set is the model's own).
bool Contained(const Json& a, const Json& b) {
  if (!a.is_array() || !b.is_array()) return false;
  std::set<long long> sb;
  for (const auto& v : b) sb.insert(v.get<long long>());
  for (const auto& v : a)
    if (!sb.count(v.get<long long>())) return false;
  return true;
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
          {"source", std::string(pareto::ToString(pt.source))},
          {"starts", pt.starts},
          {"random_starts", pt.random_starts},
          {"random_j1_min", Real(pt.random_j1_min)},
          {"random_j1_median", Real(pt.random_j1_median)},
          {"random_phi_met_fraction", pt.random_phi_met_fraction},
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
    for (const auto& g : s.seeds) ReadSeed(s, g);
  };
  k.run = [](const Reader& spec, JobContext& ctx) {
    const ParetoSpec s = ReadSpec(spec);
    const std::size_t nf = s.optimize_specs.size();
    std::vector<optimize::OptimizeSpec> specs;
    for (std::size_t f = 0; f < nf; ++f) specs.push_back(ReadFront(spec, s, f));
    // Smaller actuator sets first, so a larger set can start from the designs of every set it
    // contains (extra gains at zero): its front is then never above theirs.
    std::vector<std::size_t> order(nf);
    for (std::size_t f = 0; f < nf; ++f) order[f] = f;
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      const std::size_t na = s.actuated[a].is_array() ? s.actuated[a].size() : 0;
      const std::size_t nb = s.actuated[b].is_array() ? s.actuated[b].size() : 0;
      return na < nb;
    });
    std::vector<std::vector<pareto::FrontPoint>> fronts_out(nf);
    std::vector<std::vector<std::size_t>> seeded_from(nf);
    std::string formulation, backend_name;
    for (std::size_t done = 0; done < nf; ++done) {
      const std::size_t f = order[done];
      const optimize::OptimizeSpec& os = specs[f];
      formulation = std::string(optimize::ToString(os.problem.formulation));
      backend_name = std::string(optimize::ToString(os.backend));
      const auto backend = optimize::MakeBackend(os.backend);
      pareto::SweepOptions sweep = s.sweep;
      for (const auto& g : s.seeds)
        if (g.front == f) sweep.seeds.push_back(ReadSeed(s, g));
      if (s.nested_warm_start) {
        for (std::size_t d = 0; d < done; ++d) {
          const std::size_t g = order[d];
          if (!Contained(s.actuated[g], s.actuated[f]) || s.actuated[g] == s.actuated[f]) continue;
          bool all = true;
          for (const auto& pt : fronts_out[g]) {
            Eigen::VectorXd q;
            if (!pareto::EmbedDesign(*specs[g].problem.model, pt.best.parameters, os.problem, &q)) {
              all = false;
              continue;
            }
            sweep.seeds.push_back({pt.phi, q});
          }
          if (all) seeded_from[f].push_back(g);
        }
      }
      ctx.Progress(double(done) / double(nf), "front " + std::to_string(f + 1));
      fronts_out[f] = pareto::Sweep(os.problem, *backend, os.solver, sweep, ctx.options().seed, ctx.options().threads, ctx);
    }
    Json fronts = Json::array(), summary = Json::array(), nesting = Json::array();
    for (std::size_t f = 0; f < nf; ++f) {
      const optimize::OptimizeSpec& os = specs[f];
      const std::vector<pareto::FrontPoint>& front = fronts_out[f];
      Json points = Json::array();
      double best_j1 = INFINITY, best_j2 = 0;
      for (const auto& pt : front) {
        points.push_back(PointJson(os.problem, pt));
        if (pt.best.figures.phi_met && pt.best.figures.j_comp < best_j1) {
          best_j1 = pt.best.figures.j_comp;
          best_j2 = pt.best.figures.max_unspecified_real;
        }
      }
      const double violation = pareto::MonotoneViolation(front);
      Json seeded = Json::array();
      for (std::size_t g : seeded_from[f]) seeded.push_back(g);
      fronts.push_back({{"actuated", s.actuated[f]},
                        {"inputs", os.problem.model->inputs()},
                        {"monotone_violation", violation},
                        {"seeded_from", seeded},
                        {"points", points}});
      summary.push_back("inputs " + s.actuated[f].dump() + ": " + std::to_string(front.size()) + " points, least J1 " +
                        (std::isfinite(best_j1) ? Num(best_j1) : std::string("- (no point met its bound)")) +
                        " at J2 = " + Num(best_j2) + "; J1 " + Num(front.back().best.figures.j_comp) +
                        " at the tightest bound " + Num(front.back().phi) +
                        (violation > 0 ? "; J1 rises by " + Num(violation) + " as phi loosens" : std::string()));
      // Every front it contains: J1 no worse at every bound both met.
      for (std::size_t g : seeded_from[f]) {
        double excess = 0;
        for (const auto& a : front) {
          for (const auto& b : fronts_out[g]) {
            if (std::abs(a.phi - b.phi) > 1e-12 * (1 + std::abs(a.phi))) continue;
            if (!b.best.figures.phi_met) continue;
            const double worse = a.best.figures.phi_met ? a.best.figures.j_comp - b.best.figures.j_comp : INFINITY;
            excess = std::max(excess, worse);
          }
        }
        nesting.push_back({{"smaller", g}, {"larger", f}, {"max_excess", Real(excess)}, {"holds", excess <= 0}});
      }
    }
    return Json{{"formulation", formulation}, {"backend", backend_name}, {"fronts", fronts},
                {"nesting", nesting}, {"summary", summary}};
  };
  return k;
}

}  // namespace modeshaper::internal
