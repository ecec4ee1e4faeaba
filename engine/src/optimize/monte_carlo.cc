// Seeded Monte Carlo over random starts (thesis ch. VI sec. III.3), across the job's threads.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <random>
#include <thread>

#include "optimize/study.h"

namespace modeshaper::optimize {
namespace {

// SplitMix64: decorrelates the per-trial seeds derived from (seed, trial).
std::uint64_t Mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

namespace internal {

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double pos = q * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (pos - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

}  // namespace internal

Eigen::VectorXd RandomStart(const OptimizeProblem& problem, std::uint64_t seed, int trial) {
  std::mt19937_64 rng(Mix(seed ^ Mix(static_cast<std::uint64_t>(trial) + 1)));
  Eigen::VectorXd d(static_cast<Eigen::Index>(problem.design.size()));
  for (std::size_t k = 0; k < problem.design.size(); ++k) {
    const auto& b = problem.bounds[k];
    d(static_cast<Eigen::Index>(k)) = std::uniform_real_distribution<double>(b.start_lower, b.start_upper)(rng);
  }
  return FullParameters(problem, d);
}

namespace internal {

StudySummary Summarize(const std::vector<TrialResult>& trials, double best_fraction) {
  StudySummary s;
  const int total = static_cast<int>(trials.size());
  s.trials = total;
  std::vector<double> j;
  int met = 0;
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < total; ++k) {
    const auto& t = trials[static_cast<std::size_t>(k)];
    j.push_back(t.figures.j_comp);
    s.evaluations += t.solve.evaluations;
    if (t.figures.phi_met) ++met;
    if (t.figures.phi_met && t.figures.j_comp < best) {
      best = t.figures.j_comp;
      s.best_trial = k;
    }
  }
  if (s.best_trial < 0 && total > 0) s.best_trial = static_cast<int>(std::min_element(j.begin(), j.end()) - j.begin());
  if (total > 0) {
    s.j_min = Quantile(j, 0);
    s.j_q1 = Quantile(j, 0.25);
    s.j_median = Quantile(j, 0.5);
    s.j_q3 = Quantile(j, 0.75);
    s.j_max = Quantile(j, 1);
    s.phi_met_fraction = static_cast<double>(met) / total;
    // Within (1 + f) of the best, or 1e-10 above it: designs at round-off J all count.
    auto near = [&](double value, double of) { return value <= of * (1 + best_fraction) + 1e-10; };
    int near_met = 0, near_any = 0;
    for (const auto& t : trials) {
      if (t.figures.phi_met && near(t.figures.j_comp, best)) ++near_met;
      if (near(t.figures.j_comp, s.j_min)) ++near_any;
    }
    s.within_best_fraction = static_cast<double>(near_met) / total;
    s.within_best_j_fraction = static_cast<double>(near_any) / total;
  }
  return s;
}

}  // namespace internal

StudyResult MonteCarlo(const OptimizeProblem& problem, const Backend& backend, const SolverOptions& options,
                       const StudyOptions& study, const JobContext& ctx) {
  CheckProblem(problem, "/spec");
  const internal::DesignNlp nlp(problem, "/spec");
  const int total = static_cast<int>(study.starts.size()) + study.random_trials;
  StudyResult out;
  out.trials.resize(static_cast<std::size_t>(total));
  std::vector<char> done(static_cast<std::size_t>(total), 0);
  std::atomic<int> next{0}, finished{0};
  const auto t0 = std::chrono::steady_clock::now();
  auto work = [&](bool report) {
    for (int k; (k = next.fetch_add(1)) < total;) {
      if (ctx.ShouldStop()) break;
      const auto ks = static_cast<std::size_t>(k);
      const Eigen::VectorXd start = ks < study.starts.size() ? study.starts[ks]
                                                             : RandomStart(problem, study.seed, k - static_cast<int>(study.starts.size()));
      SolverOptions o = options;
      o.pattern.seed = Mix(study.seed + 0x51ed * static_cast<std::uint64_t>(k + 1));
      out.trials[ks] = internal::Solve(nlp, backend, o, start, ctx);
      done[ks] = 1;
      const int f = ++finished;
      if (report) ctx.Progress(static_cast<double>(f) / total, "trials");
    }
  };
  const int threads = std::clamp(study.threads, 1, std::max(1, total));
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back(work, false);
  work(true);
  for (auto& t : pool) t.join();
  // Trials that never started (cancel, deadline) are reported as such, from their start.
  for (int k = 0; k < total; ++k) {
    auto& t = out.trials[static_cast<std::size_t>(k)];
    if (done[static_cast<std::size_t>(k)]) continue;
    const Eigen::VectorXd start = static_cast<std::size_t>(k) < study.starts.size()
                                      ? study.starts[static_cast<std::size_t>(k)]
                                      : RandomStart(problem, study.seed, k - static_cast<int>(study.starts.size()));
    t.parameters = start;
    t.figures = Figures(problem, start);
    t.status = t.solve.status = ctx.Cancelled() ? SolveStatus::kCancelled : SolveStatus::kTimedOut;
    t.solve.raw_status = "not_started";
  }
  out.summary = internal::Summarize(out.trials, study.best_fraction);
  out.summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace modeshaper::optimize
