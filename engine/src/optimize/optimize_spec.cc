// JSON -> OptimizeSpec: model, targets, phi, formulation, norm, bounds, backend, starts.
#include "modeshaper/optimize/spec.h"

#include <cmath>
#include <set>
#include <sstream>

namespace modeshaper::optimize {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

// eq. 101: x = [lambda x_s; x_s] for models whose states are [velocities; positions].
Eigen::VectorXcd FromPositions(const Reader& r, std::complex<double> lambda, const models::PlantModel& m) {
  const Eigen::VectorXcd xs = r.ComplexVector();
  const int n = m.states();
  if (2 * xs.size() != n) r.Fail("has " + std::to_string(xs.size()) + " entries: the model has " + std::to_string(n) + " states, so give " + std::to_string(n / 2));
  for (int i = 0; i < n; ++i) {
    const bool second_half = i >= n / 2;
    if (m.state_info()[static_cast<std::size_t>(i)].kinematic != second_half) {
      r.Fail("needs a model with states [velocities; positions] (model " + m.type() + " is not)");
    }
  }
  Eigen::VectorXcd x(n);
  x << lambda * xs, xs;
  return x;
}

std::vector<Target> ReadTargets(const Reader& spec, const models::PlantModel& m) {
  Reader ts = spec.At("targets");
  if (ts.Size() == 0) ts.Fail("must not be empty");
  const bool conjugates = spec.Bool("conjugates", true);
  std::vector<Target> out;
  for (std::size_t k = 0; k < ts.Size(); ++k) {
    Reader t = ts.At(k);
    t.OnlyKeys({"eigenvalue", "eigenvector", "positions"});
    Target target;
    target.eigenvalue = t.At("eigenvalue").Complex();
    if (!std::isfinite(target.eigenvalue.real()) || !std::isfinite(target.eigenvalue.imag())) t.At("eigenvalue").Fail("must be finite", ErrorCode::kNonFinite);
    if (t.Has("eigenvector") == t.Has("positions")) t.Fail("give exactly one of 'eigenvector' or 'positions'");
    if (auto v = t.Find("eigenvector")) {
      target.eigenvector = v->ComplexVector();
      if (target.eigenvector.size() != m.states()) v->Fail("has " + std::to_string(target.eigenvector.size()) + " entries, the model has " + std::to_string(m.states()) + " states");
    } else {
      target.eigenvector = FromPositions(t.At("positions"), target.eigenvalue, m);
    }
    if (!target.eigenvector.allFinite()) t.Fail("eigenvector must be finite", ErrorCode::kNonFinite);
    if (!(target.eigenvector.norm() > 0)) t.Fail("eigenvector must not be zero", ErrorCode::kZeroEigenvector);
    out.push_back(target);
    if (conjugates && target.eigenvalue.imag() != 0.0) out.push_back({std::conj(target.eigenvalue), target.eigenvector.conjugate()});
  }
  if (static_cast<int>(out.size()) > m.states()) ts.Fail(std::to_string(out.size()) + " eigenstates (conjugates included) for " + std::to_string(m.states()) + " states");
  return out;
}

// [lo, hi] (null = unbounded) or {"lower", "upper", "start": [a, b]}.
void ReadBound(const Reader& r, VariableBound* b, bool* start_given) {
  auto num = [](const Reader& v, double inf) { return v.json().is_null() ? inf : v.Number(); };
  if (r.json().is_array()) {
    if (r.Size() != 2) r.Fail("expected [lower, upper] (null for unbounded)");
    b->lower = num(r.At(std::size_t{0}), -kInf);
    b->upper = num(r.At(std::size_t{1}), kInf);
  } else {
    r.OnlyKeys({"lower", "upper", "start"});
    if (auto lo = r.Find("lower")) b->lower = num(*lo, -kInf);
    if (auto hi = r.Find("upper")) b->upper = num(*hi, kInf);
    if (auto s = r.Find("start")) {
      if (s->Size() != 2) s->Fail("expected [lower, upper]");
      b->start_lower = s->At(std::size_t{0}).Number();
      b->start_upper = s->At(std::size_t{1}).Number();
      *start_given = true;
    }
  }
  if (!(b->lower <= b->upper)) r.Fail("contradictory bounds: lower " + Num(b->lower) + " > upper " + Num(b->upper));
}

void ReadBounds(const Reader& spec, const models::PlantModel& m, OptimizeProblem* p) {
  const int np = m.parameter_count();
  std::vector<VariableBound> bounds(static_cast<std::size_t>(np));
  std::vector<char> given(static_cast<std::size_t>(np), 0), start_given(static_cast<std::size_t>(np), 0);
  std::vector<std::string> origin(static_cast<std::size_t>(np));
  std::set<int> fixed;
  std::optional<Reader> br = spec.Find("bounds");
  const std::string bpath = spec.path() + "/bounds";
  if (br) {
    br->OnlyKeys({"preset", "groups", "parameters", "fixed"});
    if (auto f = br->Find("fixed")) {
      for (std::size_t k = 0; k < f->Size(); ++k) {
        const std::string name = f->At(k).String();
        const int idx = m.IndexOf(name);
        if (idx < 0) f->At(k).Fail("unknown parameter '" + name + "' for model " + m.type());
        fixed.insert(idx);
      }
    }
    if (auto preset = br->Find("preset")) {
      const std::string name = preset->String();
      if (name != "tight" && name != "loose") preset->Fail("unknown preset '" + name + "' (known: tight, loose)");
      for (int i = 0; i < np; ++i) {
        const std::string g = ParameterGroup(m.parameters()[static_cast<std::size_t>(i)]);
        for (const auto& [group, tb] : TightBounds()) {
          if (group != g) continue;
          auto& b = bounds[static_cast<std::size_t>(i)];
          b = {tb.lower, name == "tight" ? tb.upper : kInf, tb.lower, tb.upper};
          given[static_cast<std::size_t>(i)] = start_given[static_cast<std::size_t>(i)] = 1;
          origin[static_cast<std::size_t>(i)] = preset->path();
        }
      }
    }
    if (auto groups = br->Find("groups")) {
      if (!groups->json().is_object()) groups->Fail("expected an object of group: bound");
      for (auto it = groups->json().begin(); it != groups->json().end(); ++it) {
        Reader gr = groups->At(it.key());
        int hits = 0;
        for (int i = 0; i < np; ++i) {
          if (ParameterGroup(m.parameters()[static_cast<std::size_t>(i)]) != it.key()) continue;
          bool sg = false;
          VariableBound b;
          ReadBound(gr, &b, &sg);
          bounds[static_cast<std::size_t>(i)] = b;
          given[static_cast<std::size_t>(i)] = 1;
          start_given[static_cast<std::size_t>(i)] = sg;
          origin[static_cast<std::size_t>(i)] = gr.path();
          ++hits;
        }
        if (hits == 0) gr.Fail("model " + m.type() + " has no parameter in group '" + it.key() + "' (groups: mass, length, inertia, spring, damper, gain, entry, other)");
      }
    }
    if (auto params = br->Find("parameters")) {
      if (!params->json().is_object()) params->Fail("expected an object of name: bound");
      for (auto it = params->json().begin(); it != params->json().end(); ++it) {
        Reader pr = params->At(it.key());
        const int idx = m.IndexOf(it.key());
        if (idx < 0) pr.Fail("unknown parameter '" + it.key() + "' for model " + m.type());
        bool sg = false;
        VariableBound b;
        ReadBound(pr, &b, &sg);
        bounds[static_cast<std::size_t>(idx)] = b;
        given[static_cast<std::size_t>(idx)] = 1;
        start_given[static_cast<std::size_t>(idx)] = sg;
        origin[static_cast<std::size_t>(idx)] = pr.path();
      }
    }
  }
  for (int i = 0; i < np; ++i) {
    if (fixed.count(i)) continue;
    const auto& info = m.parameters()[static_cast<std::size_t>(i)];
    auto& b = bounds[static_cast<std::size_t>(i)];
    const std::string where = given[static_cast<std::size_t>(i)] ? origin[static_cast<std::size_t>(i)] : bpath;
    if (!given[static_cast<std::size_t>(i)]) {
      b.lower = info.lower;
      b.upper = info.upper;
    }
    const bool positive = info.kind == models::ParameterKind::kPhysical && info.lower == 0.0;
    if (b.lower < info.lower || (positive && !(b.lower > 0))) {
      throw JobError(ErrorCode::kInvalidSpec, where,
                     where + ": lower bound " + Num(b.lower) + " of " + info.name + " (" + info.description + ") must be " + (positive ? "> 0" : ">= " + Num(info.lower)));
    }
    if (b.upper > info.upper) throw JobError(ErrorCode::kInvalidSpec, where, where + ": upper bound of " + info.name + " must be <= " + Num(info.upper));
    if (!start_given[static_cast<std::size_t>(i)]) {
      b.start_lower = b.lower;
      b.start_upper = b.upper;
    }
    if (!std::isfinite(b.start_lower) || !std::isfinite(b.start_upper)) {
      throw JobError(ErrorCode::kInvalidSpec, where,
                     where + ": " + info.name + " (" + ParameterGroup(info) + ") needs finite bounds or a start range to draw starts from; give bounds.parameters." + info.name + " or list it in bounds.fixed");
    }
    if (!(b.start_lower >= b.lower && b.start_upper <= b.upper && b.start_lower <= b.start_upper)) {
      throw JobError(ErrorCode::kInvalidSpec, where, where + ": start range of " + info.name + " must lie inside its bounds");
    }
    p->design.push_back(i);
    p->bounds.push_back(b);
  }
  if (p->design.empty()) throw JobError(ErrorCode::kInvalidSpec, bpath + "/fixed", bpath + "/fixed: every parameter is fixed, nothing to design");
}

void ReadBackend(const Reader& spec, OptimizeSpec* s) {
  std::optional<Reader> b = spec.Find("backend");
  if (!b) return;
  const bool is_object = b->json().is_object();
  const std::string name = is_object ? b->String("name") : b->String();
  Reader at = is_object ? b->At("name") : *b;
  SolverOptions& o = s->solver;
  if (name == "ipopt") {
    s->backend = BackendKind::kIpopt;
    if (is_object) {
      b->OnlyKeys({"name", "hessian", "tolerance", "constraint_tolerance", "max_iterations", "lbfgs_memory", "mu_oracle"});
      if (b->Has("hessian")) {
        const std::string h = b->String("hessian");
        if (h == "gauss_newton") o.ipopt.hessian = IpoptOptions::Hessian::kGaussNewton;
        else if (h == "limited_memory") o.ipopt.hessian = IpoptOptions::Hessian::kLimitedMemory;
        else b->At("hessian").Fail("unknown hessian '" + h + "' (known: gauss_newton, limited_memory)");
      }
      o.ipopt.tolerance = b->Number("tolerance", o.ipopt.tolerance);
      o.ipopt.constraint_tolerance = b->Number("constraint_tolerance", o.ipopt.constraint_tolerance);
      o.ipopt.max_iterations = static_cast<int>(b->IntegerIn("max_iterations", 0, 1000000, o.ipopt.max_iterations));
      o.ipopt.lbfgs_memory = static_cast<int>(b->IntegerIn("lbfgs_memory", 1, 1000, o.ipopt.lbfgs_memory));
      if (b->Has("mu_oracle")) {
        const std::string m = b->String("mu_oracle");
        if (m == "auto") o.ipopt.mu_oracle = IpoptOptions::MuOracle::kAuto;
        else if (m == "quality_function") o.ipopt.mu_oracle = IpoptOptions::MuOracle::kQualityFunction;
        else if (m == "probing") o.ipopt.mu_oracle = IpoptOptions::MuOracle::kProbing;
        else b->At("mu_oracle").Fail("unknown mu_oracle '" + m + "' (known: auto, quality_function, probing)");
      }
    }
  } else if (name == "pattern_search") {
    s->backend = BackendKind::kPatternSearch;
    if (is_object) {
      b->OnlyKeys({"name", "poll", "barrier", "initial_mesh", "expansion", "contraction", "mesh_tolerance",
                   "max_evaluations", "max_iterations", "opportunistic", "stall_iterations", "stall_tolerance",
                   "variable_projection", "search"});
      const std::string poll = b->String("poll", "mads_conforming");
      if (poll == "gps_2n") o.pattern.poll = PatternSearchOptions::Poll::kGps2N;
      else if (poll == "mads_orthogonal") o.pattern.poll = PatternSearchOptions::Poll::kMadsOrthogonal;
      else if (poll == "mads_conforming") o.pattern.poll = PatternSearchOptions::Poll::kMadsConforming;
      else b->At("poll").Fail("unknown poll '" + poll + "' (known: gps_2n, mads_orthogonal, mads_conforming)");
      const std::string barrier = b->String("barrier", "progressive");
      if (barrier == "progressive") o.pattern.barrier = PatternSearchOptions::Barrier::kProgressive;
      else if (barrier == "extreme") o.pattern.barrier = PatternSearchOptions::Barrier::kExtreme;
      else b->At("barrier").Fail("unknown barrier '" + barrier + "' (known: progressive, extreme)");
      o.pattern.initial_mesh = b->Number("initial_mesh", o.pattern.initial_mesh);
      o.pattern.expansion = b->Number("expansion", o.pattern.expansion);
      o.pattern.contraction = b->Number("contraction", o.pattern.contraction);
      if (b->Has("mesh_tolerance")) {
        o.pattern.mesh_tolerance = b->Number("mesh_tolerance");
        if (!(*o.pattern.mesh_tolerance > 0)) b->At("mesh_tolerance").Fail("must be > 0");
      }
      o.pattern.max_evaluations = static_cast<int>(b->IntegerIn("max_evaluations", 0, 100000000, 0));
      o.pattern.max_iterations = static_cast<int>(b->IntegerIn("max_iterations", 0, 100000000, 0));
      o.pattern.opportunistic = b->Bool("opportunistic", true);
      if (b->Has("stall_iterations"))
        o.pattern.stall_iterations = static_cast<int>(b->IntegerIn("stall_iterations", 0, 100000000, 0));
      if (b->Has("stall_tolerance")) {
        o.pattern.stall_tolerance = b->Number("stall_tolerance");
        if (!(*o.pattern.stall_tolerance >= 0)) b->At("stall_tolerance").Fail("must be >= 0");
      }
      o.pattern.variable_projection = b->Bool("variable_projection", o.pattern.variable_projection);
      if (b->Has("search")) {
        const std::string search = b->String("search");
        if (search == "none") o.pattern.search = PatternSearchOptions::Search::kNone;
        else if (search == "model") o.pattern.search = PatternSearchOptions::Search::kModel;
        else b->At("search").Fail("unknown search '" + search + "' (known: none, model)");
      }
    }
  } else if (name == "cobyla") {
    s->backend = BackendKind::kCobyla;
    if (is_object) {
      b->OnlyKeys({"name", "initial_step", "xtol_rel", "ftol_rel", "max_evaluations"});
      o.cobyla.initial_step = b->Number("initial_step", o.cobyla.initial_step);
      o.cobyla.xtol_rel = b->Number("xtol_rel", o.cobyla.xtol_rel);
      o.cobyla.ftol_rel = b->Number("ftol_rel", o.cobyla.ftol_rel);
      o.cobyla.max_evaluations = static_cast<int>(b->IntegerIn("max_evaluations", 0, 100000000, 0));
    }
  } else {
    at.Fail("unknown backend '" + name + "' (known: ipopt, pattern_search, cobyla)");
  }
  std::string why;
  if (!o.IsValid(&why)) b->Fail(why);
}

void ReadStarts(const Reader& spec, const OptimizeProblem& p, StudyOptions* st) {
  std::optional<Reader> s = spec.Find("starts");
  if (!s) {
    st->random_trials = 1;
    return;
  }
  s->OnlyKeys({"random", "points"});
  st->random_trials = static_cast<int>(s->IntegerIn("random", 0, 100000, 0));
  if (auto pts = s->Find("points")) {
    for (std::size_t k = 0; k < pts->Size(); ++k) {
      Reader pt = pts->At(k);
      if (!pt.json().is_object()) pt.Fail("expected an object of parameter name: value");
      Eigen::VectorXd full = p.nominal;
      for (auto it = pt.json().begin(); it != pt.json().end(); ++it) {
        Reader v = pt.At(it.key());
        const int idx = p.model->IndexOf(it.key());
        if (idx < 0) v.Fail("unknown parameter '" + it.key() + "'");
        full(idx) = v.Number();
      }
      for (std::size_t d = 0; d < p.design.size(); ++d) {
        const double v = full(p.design[d]);
        const auto& b = p.bounds[d];
        if (!(v >= b.lower && v <= b.upper)) {
          const std::string name = p.model->parameters()[static_cast<std::size_t>(p.design[d])].name;
          const std::string where = pt.path() + "/" + name;
          throw JobError(ErrorCode::kInvalidSpec, where,
                         where + " = " + Num(v) + ": start outside its bounds [" + Num(b.lower) + ", " + Num(b.upper) + "]");
        }
      }
      st->starts.push_back(full);
    }
  }
  if (st->random_trials + static_cast<int>(st->starts.size()) == 0) s->Fail("give at least one start (random or points)");
}

}  // namespace

const std::vector<std::pair<std::string, GroupBound>>& TightBounds() {
  static const std::vector<std::pair<std::string, GroupBound>> table = {
      {"mass", {0.01, 0.05}}, {"length", {0.01, 0.05}}, {"inertia", {0.01, 0.011}},
      {"spring", {0.01, 0.05}}, {"gain", {-0.1, 0.1}}};
  return table;
}

std::string ParameterGroup(const models::Parameter& p) {
  if (p.kind == models::ParameterKind::kGain) return "gain";
  if (p.unit == "kg") return "mass";
  if (p.unit == "m") return "length";
  if (p.unit == "kg*m^2") return "inertia";
  if (p.unit == "N*m/rad" || p.unit == "N/m") return "spring";
  if (p.unit == "N*m*s/rad" || p.unit == "N*s/m") return "damper";
  if (p.unit.empty()) return "entry";
  return "other";
}

OptimizeSpec ReadOptimizeSpec(const Reader& spec) {
  spec.OnlyKeys({"model", "targets", "conjugates", "phi", "formulation", "norm", "backend", "bounds", "starts",
                 "relaxed", "phi_tolerance", "trial_time_limit_s", "diagnostics", "report_trials"});
  OptimizeSpec s;
  models::ModelInstance mi = models::ReadModel(spec.At("model"));
  OptimizeProblem& p = s.problem;
  p.nominal = mi.parameters;
  p.model = std::shared_ptr<const models::PlantModel>(std::move(mi.model));
  p.targets = ReadTargets(spec, *p.model);
  p.phi = spec.Number("phi");
  const std::string f = spec.String("formulation", "strict");
  if (f == "strict") p.formulation = Formulation::kStrict;
  else if (f == "relaxed") p.formulation = Formulation::kRelaxed;
  else spec.At("formulation").Fail("unknown formulation '" + f + "' (known: strict, relaxed)");
  const std::string norm = spec.String("norm", "frobenius");
  if (norm == "frobenius") p.norm = Norm::kFrobenius;
  else if (norm == "one") p.norm = Norm::kOne;
  else if (norm == "infinity") p.norm = Norm::kInfinity;
  else if (norm == "two") p.norm = Norm::kTwo;
  else spec.At("norm").Fail("unknown norm '" + norm + "' (known: frobenius, one, infinity, two)");
  p.phi_tolerance = spec.Number("phi_tolerance", p.phi_tolerance);
  if (auto r = spec.Find("relaxed")) {
    r->OnlyKeys({"eigenvalue_lower", "independence"});
    p.relaxed_eigenvalue_lower = r->Number("eigenvalue_lower", p.relaxed_eigenvalue_lower);
    p.relaxed_independence = r->Number("independence", p.relaxed_independence);
  }
  ReadBounds(spec, *p.model, &p);
  CheckProblem(p, spec.path());
  CheckPhiBelowTargets(p, spec.path());
  ReadBackend(spec, &s);
  s.solver.time_limit_s = spec.Number("trial_time_limit_s", 0.0);
  if (!(s.solver.time_limit_s >= 0)) spec.At("trial_time_limit_s").Fail("must be >= 0");
  // Capability: a derivative backend cannot take the 1 or infinity norm.
  MakeBackend(s.backend)->CheckCapable(IsSmooth(p.norm), 0, spec.path() + "/norm");
  ReadStarts(spec, p, &s.study);
  if (auto d = spec.Find("diagnostics")) {
    d->OnlyKeys({"reference_state"});
    s.reference_state = static_cast<int>(d->IntegerIn("reference_state", 1, p.model->states(), 1)) - 1;
  }
  for (std::size_t k = 0; k < p.targets.size(); ++k) {
    if (std::abs(p.targets[k].eigenvector(s.reference_state)) == 0.0) {
      throw JobError(ErrorCode::kInvalidSpec, spec.path() + "/diagnostics/reference_state",
                     "the reference state is zero in a target eigenvector: pick another");
    }
  }
  s.report_trials = spec.Bool("report_trials", true);
  return s;
}

}  // namespace modeshaper::optimize
