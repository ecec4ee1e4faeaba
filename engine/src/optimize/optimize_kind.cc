// The `optimize` job kind: JSON <-> OptimizeSpec / StudyResult.
#include "core/kinds.h"
#include "modeshaper/optimize/spec.h"

namespace modeshaper::internal {
namespace {

using namespace modeshaper::optimize;

Json Real(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json Parameters(const OptimizeProblem& p, const Eigen::VectorXd& full) {
  Json out = Json::object();
  for (std::size_t k = 0; k < p.design.size(); ++k) out[p.model->parameters()[static_cast<std::size_t>(p.design[k])].name] = full(p.design[k]);
  return out;
}

Json TrialJson(int index, const TrialResult& t) {
  return {{"trial", index},
          {"status", std::string(ToString(t.status))},
          {"raw_status", t.solve.raw_status},
          {"j_comp", Real(t.figures.j_comp)},
          {"j_norm", Real(t.figures.j_norm)},
          {"max_unspecified_real", Real(t.figures.max_unspecified_real)},
          {"phi_met", t.figures.phi_met},
          {"seconds", t.solve.seconds},
          {"evaluations", t.solve.evaluations},
          {"iterations", t.solve.iterations}};
}

Json DiagnosticsJson(const OptimizeProblem& p, const EigenMatchDiagnostics& d) {
  Json targets = Json::array();
  for (Eigen::Index k = 0; k < d.target_eigenvalues.size(); ++k) {
    Json elements = Json::array();
    for (Eigen::Index s = 0; s < d.phase_error.cols(); ++s) {
      elements.push_back({{"state", p.model->state_info()[static_cast<std::size_t>(s)].name},
                          {"phase_error", d.phase_error(k, s)},
                          {"relative_amplitude_error", d.amplitude_error(k, s)}});
    }
    targets.push_back({{"target_eigenvalue", ToJson(d.target_eigenvalues(k))},
                       {"achieved_eigenvalue", ToJson(d.achieved_eigenvalues(k))},
                       {"eigenvalue_error", std::abs(d.achieved_eigenvalues(k) - d.target_eigenvalues(k))},
                       {"achieved_eigenvector", ToJson(Eigen::VectorXcd(d.achieved_eigenvectors.col(k)))},
                       {"elements", elements}});
  }
  return {{"reference_state", d.reference_state + 1},
          {"targets", targets},
          {"unspecified_eigenvalues", ToJson(d.unspecified_eigenvalues)},
          {"phi", p.phi}};
}

Json ResultJson(const OptimizeSpec& s, const StudyResult& r) {
  const OptimizeProblem& p = s.problem;
  const StudySummary& sum = r.summary;
  Json counts = Json::object();
  for (const auto& t : r.trials) counts[std::string(ToString(t.status))] = counts.value(std::string(ToString(t.status)), 0) + 1;
  Json out = {
      {"formulation", std::string(ToString(p.formulation))},
      {"norm", std::string(ToString(p.norm))},
      {"backend", std::string(ToString(s.backend))},
      {"phi", p.phi},
      {"design_variables", Json::array()},
      {"summary",
       {{"trials", sum.trials},
        {"j_comp", {{"min", Real(sum.j_min)}, {"q1", Real(sum.j_q1)}, {"median", Real(sum.j_median)}, {"q3", Real(sum.j_q3)}, {"max", Real(sum.j_max)}}},
        {"phi_met_fraction", sum.phi_met_fraction},
        {"within_1pct_of_best_fraction", sum.within_best_fraction},
        {"within_1pct_of_best_j_fraction", sum.within_best_j_fraction},
        {"status_counts", counts},
        {"evaluations", sum.evaluations},
        {"seconds", sum.seconds}}},
  };
  for (int i : p.design) out["design_variables"].push_back(p.model->parameters()[static_cast<std::size_t>(i)].name);
  if (sum.best_trial >= 0) {
    const TrialResult& b = r.trials[static_cast<std::size_t>(sum.best_trial)];
    Json best = TrialJson(sum.best_trial, b);
    best["parameters"] = Parameters(p, b.parameters);
    best["model"] = models::ModelJson(*p.model, b.parameters);
    best["diagnostics"] = DiagnosticsJson(p, Diagnose(p, b.parameters, s.reference_state));
    out["best"] = best;
  }
  if (s.report_trials) {
    Json trials = Json::array();
    for (std::size_t k = 0; k < r.trials.size(); ++k) trials.push_back(TrialJson(static_cast<int>(k), r.trials[k]));
    out["trials"] = trials;
  }
  return out;
}

}  // namespace

JobKind OptimizeKind() {
  JobKind k;
  k.name = "optimize";
  k.summary = "subset of eigenstates + phi + bounds -> parameters and gains, strict/relaxed, Monte Carlo (ch. VI)";
  k.validate = [](const Reader& spec) { ReadOptimizeSpec(spec); };
  k.run = [](const Reader& spec, JobContext& ctx) {
    OptimizeSpec s = ReadOptimizeSpec(spec);
    s.study.seed = ctx.options().seed;
    s.study.threads = ctx.options().threads;
    auto backend = MakeBackend(s.backend);
    ctx.Progress(0.0, "trials");
    StudyResult r = MonteCarlo(s.problem, *backend, s.solver, s.study, ctx);
    // A deadline keeps the finished trials (the rest report timed_out); a cancel is an error.
    if (ctx.Cancelled()) ctx.CheckStop();
    return ResultJson(s, r);
  };
  return k;
}

}  // namespace modeshaper::internal
