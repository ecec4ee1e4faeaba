#include "modeshaper/pareto/pareto.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "modeshaper/job.h"

namespace modeshaper::pareto {
namespace {

bool SamePhi(double a, double b) { return std::abs(a - b) <= 1e-12 * (1 + std::abs(a)); }

double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Re-solves from `point->best` while that improves J1 by more than a relative 1e-9.
void Polish(const optimize::OptimizeProblem& p, const optimize::Backend& backend, const optimize::SolverOptions& solver,
            int rounds, const JobContext& ctx, FrontPoint* point) {
  for (int r = 0; r < rounds; ++r) {
    ctx.CheckStop();
    optimize::TrialResult t = optimize::Optimize(p, backend, solver, point->best.parameters, ctx);
    ++point->starts;
    const double before = point->best.figures.j_comp;
    const bool met_before = point->best.figures.phi_met;
    if (!Better(t, point->best)) break;
    point->best = std::move(t);
    point->source = Source::kPolish;
    if (met_before && point->best.figures.j_comp > before * (1 - 1e-9)) break;
  }
}

}  // namespace

std::string_view ToString(Source s) {
  switch (s) {
    case Source::kRandom: return "random";
    case Source::kWarmStart: return "warm_start";
    case Source::kSeed: return "seed";
    case Source::kTighterPoint: return "tighter_point";
    case Source::kPolish: return "polish";
  }
  return "random";
}

bool Better(const optimize::TrialResult& a, const optimize::TrialResult& b) {
  if (a.figures.phi_met != b.figures.phi_met) return a.figures.phi_met;
  return a.figures.j_comp < b.figures.j_comp;
}

optimize::TrialResult Evaluate(const optimize::OptimizeProblem& problem, const Eigen::VectorXd& parameters) {
  optimize::TrialResult t;
  t.parameters = optimize::FullParameters(problem, optimize::DesignValues(problem, parameters));
  t.figures = optimize::Figures(problem, t.parameters);
  t.status = t.solve.status = t.figures.phi_met ? SolveStatus::kConverged : SolveStatus::kPhiNotMet;
  t.solve.raw_status = "evaluated";
  return t;
}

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
    const bool use_warm = sweep.warm_start && warm.size() > 0;
    if (use_warm) study.starts.push_back(warm);
    std::vector<Eigen::VectorXd> seeds;
    for (const auto& s : sweep.seeds)
      if (SamePhi(s.phi, phis[k])) seeds.push_back(s.parameters);
    study.starts.insert(study.starts.end(), seeds.begin(), seeds.end());
    if (study.random_trials == 0 && study.starts.empty()) study.random_trials = 1;
    const optimize::StudyResult r = optimize::MonteCarlo(p, backend, solver, study, ctx);
    FrontPoint point;
    point.phi = phis[k];
    point.starts = static_cast<int>(r.trials.size());
    const std::size_t first_random = study.starts.size();
    auto source_of = [&](std::size_t i) {
      if (i >= first_random) return Source::kRandom;
      return use_warm && i == 0 ? Source::kWarmStart : Source::kSeed;
    };
    point.best = r.trials.front();
    point.source = source_of(0);
    for (std::size_t i = 1; i < r.trials.size(); ++i) {
      if (Better(r.trials[i], point.best)) {
        point.best = r.trials[i];
        point.source = source_of(i);
      }
    }
    // A seed as it is: the solve from it should not end worse, but is not trusted to.
    for (const auto& s : seeds) {
      optimize::TrialResult t = Evaluate(p, s);
      if (Better(t, point.best)) {
        point.best = std::move(t);
        point.source = Source::kSeed;
      }
    }
    std::vector<double> random_j1;
    int met = 0;
    for (std::size_t i = first_random; i < r.trials.size(); ++i) {
      random_j1.push_back(r.trials[i].figures.j_comp);
      met += r.trials[i].figures.phi_met ? 1 : 0;
    }
    point.random_starts = static_cast<int>(random_j1.size());
    point.random_j1_median = Median(random_j1);
    point.random_j1_min = random_j1.empty() ? std::numeric_limits<double>::quiet_NaN()
                                            : *std::min_element(random_j1.begin(), random_j1.end());
    point.random_phi_met_fraction = random_j1.empty() ? 0.0 : double(met) / double(random_j1.size());
    Polish(p, backend, solver, sweep.polish_rounds, ctx, &point);
    warm = point.best.parameters;
    front.push_back(std::move(point));
  }
  // Backward pass: a design meeting a tighter bound meets the looser one too.
  if (sweep.backward_pass) {
    for (std::size_t k = front.size(); k-- > 1;) {
      ctx.CheckStop();
      const FrontPoint& tighter = front[k];
      FrontPoint& looser = front[k - 1];
      if (!tighter.best.figures.phi_met) continue;
      p.phi = looser.phi;
      optimize::TrialResult as_is = Evaluate(p, tighter.best.parameters);
      if (!Better(as_is, looser.best)) continue;
      optimize::TrialResult solved = optimize::Optimize(p, backend, solver, tighter.best.parameters, ctx);
      ++looser.starts;
      looser.best = Better(solved, as_is) ? std::move(solved) : std::move(as_is);
      looser.source = Source::kTighterPoint;
    }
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

double MonotoneViolation(const std::vector<FrontPoint>& front) {
  double worst = 0;
  for (const auto& a : front) {
    for (const auto& b : front) {
      if (!(a.phi > b.phi) || !a.best.figures.phi_met || !b.best.figures.phi_met) continue;
      worst = std::max(worst, a.best.figures.j_comp - b.best.figures.j_comp);  // looser a worse than tighter b
    }
  }
  return worst;
}

bool EmbedDesign(const models::PlantModel& from, const Eigen::VectorXd& p_from, const optimize::OptimizeProblem& to,
                 Eigen::VectorXd* out) {
  const auto& tp = to.model->parameters();
  const auto& fp = from.parameters();
  Eigen::VectorXd q = to.nominal;
  for (std::size_t i = 0; i < tp.size(); ++i) {
    if (tp[i].kind == models::ParameterKind::kPhysical) {
      const int j = from.IndexOf(tp[i].name);
      if (j < 0 || fp[static_cast<std::size_t>(j)].kind != models::ParameterKind::kPhysical) return false;
      q(static_cast<Eigen::Index>(i)) = p_from(j);
    } else {
      q(static_cast<Eigen::Index>(i)) = 0.0;
      for (std::size_t j = 0; j < fp.size(); ++j) {
        if (fp[j].kind == models::ParameterKind::kGain && fp[j].description == tp[i].description) {
          q(static_cast<Eigen::Index>(i)) = p_from(static_cast<Eigen::Index>(j));
        }
      }
    }
  }
  q = optimize::FullParameters(to, optimize::DesignValues(to, q));
  for (std::size_t d = 0; d < to.design.size(); ++d) {
    const double v = q(to.design[d]);
    if (v < to.bounds[d].lower || v > to.bounds[d].upper) return false;
  }
  const Eigen::MatrixXd a = from.ClosedLoop(p_from), b = to.model->ClosedLoop(q);
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  if ((a - b).cwiseAbs().maxCoeff() > 1e-12 * (1 + a.cwiseAbs().maxCoeff())) return false;
  *out = std::move(q);
  return true;
}

}  // namespace modeshaper::pareto
