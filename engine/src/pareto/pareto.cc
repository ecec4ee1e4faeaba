#include "modeshaper/pareto/pareto.h"

#include <algorithm>
#include <functional>

#include "modeshaper/job.h"

namespace modeshaper::pareto {
namespace {

// Prefers a start that met phi, then the least J1 (eq. 29).
bool Better(const optimize::TrialResult& a, const optimize::TrialResult& b) {
  if (a.figures.phi_met != b.figures.phi_met) return a.figures.phi_met;
  return a.figures.j_comp < b.figures.j_comp;
}

}  // namespace

std::vector<FrontPoint> Sweep(const optimize::OptimizeProblem& problem, const optimize::Backend& backend,
                              const optimize::SolverOptions& solver, const SweepOptions& sweep,
                              std::uint64_t seed, int threads, const JobContext& ctx) {
  std::vector<double> phis = sweep.phis;
  std::sort(phis.begin(), phis.end(), std::greater<>());
  std::vector<FrontPoint> front;
  optimize::OptimizeProblem p = problem;
  Eigen::VectorXd warm;
  for (std::size_t k = 0; k < phis.size(); ++k) {
    ctx.CheckStop();
    ctx.Progress(double(k) / double(phis.size()), "front point");
    p.phi = phis[k];
    optimize::StudyOptions study;
    study.seed = seed + 7919 * k;
    study.threads = threads;
    study.random_trials = k == 0 ? sweep.first_random_starts : sweep.restarts_per_point;
    if (sweep.warm_start && warm.size() > 0) study.starts.push_back(warm);
    if (study.random_trials == 0 && study.starts.empty()) study.random_trials = 1;
    const optimize::StudyResult r = optimize::MonteCarlo(p, backend, solver, study, ctx);
    FrontPoint point;
    point.phi = phis[k];
    point.starts = static_cast<int>(r.trials.size());
    point.best = r.trials.front();
    for (const auto& t : r.trials)
      if (Better(t, point.best)) point.best = t;
    warm = point.best.parameters;
    front.push_back(std::move(point));
  }
  MarkDominated(&front);
  return front;
}

void MarkDominated(std::vector<FrontPoint>* front) {
  for (auto& a : *front) {
    a.dominated = false;
    if (!a.best.figures.phi_met) continue;
    for (const auto& b : *front) {
      if (&a == &b || !b.best.figures.phi_met) continue;
      const double j1a = a.best.figures.j_comp, j1b = b.best.figures.j_comp;
      const double j2a = a.best.figures.max_unspecified_real, j2b = b.best.figures.max_unspecified_real;
      if (j1b <= j1a && j2b <= j2a && (j1b < j1a || j2b < j2a)) {
        a.dominated = true;
        break;
      }
    }
  }
}

}  // namespace modeshaper::pareto
