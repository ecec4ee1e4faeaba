// Time per trial per backend on the ch. VI pendulum (strict, tight), the 2x2x2 study, and the
// SciPy SLSQP baseline of the same strict problem timed in the same run; the ratio is printed
// as a counter (baseline seconds per trial / ours). MODESHAPER_OPTIMIZE_BENCH_TRIALS sets the
// trials per configuration of the study (default 100, the thesis' count). BM_IpoptVsSlsqp
// alternates Ipopt and SLSQP rounds and prints the median round ratio.
// BM_StudyRow/* runs one row with its quality figures as counters and the process CPU time;
// MODESHAPER_OPTIMIZE_BENCH_STALL="K,tol" overrides the pattern search stall rule there,
// MODESHAPER_OPTIMIZE_BENCH_INDEPENDENCE=eps sets relaxed.independence.
// not_converged counts trials whose status is iteration_limit or infeasible; backend_not_converged
// the same for the backend's status before the polish (the counter's meaning before TrialStatus).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "modeshaper/optimize/spec.h"

namespace modeshaper::optimize {
namespace {

Json Spec(const std::string& preset, const std::string& formulation, const std::string& backend) {
  const double c = std::cos(std::numbers::pi / 4);
  Json s = {{"model", {{"type", "pendulum_chain"}, {"links", 3}, {"actuated", {1, 2}}}},
            {"targets", {{{"eigenvalue", {-0.1, std::numbers::pi / 2}}, {"positions", {{1, 0}, {c, c}, {0, 1}}}}}},
            {"phi", -0.4},
            {"formulation", formulation},
            {"backend", backend},
            {"bounds", {{"preset", preset}}}};
  return s;
}

OptimizeSpec Read(const Json& s) { return ReadOptimizeSpec(Reader(s, "/spec")); }

// One run of the SLSQP baseline: {seconds per trial, median J_comp}; NaN when it failed.
std::pair<double, double> RunSlsqp(int trials, int seed) {
  const char* root = std::getenv("MODESHAPER_SOURCE_DIR");
  const std::string script = std::string(root ? root : ".") + "/tests/baselines/optimize_slsqp.py";
  FILE* p = popen(("/usr/bin/python3 " + script + " " + std::to_string(trials) + " " + std::to_string(seed) + " 2>/dev/null").c_str(), "r");
  if (p == nullptr) return {std::nan(""), std::nan("")};
  std::string out;
  char buf[512];
  while (fgets(buf, sizeof buf, p) != nullptr) out += buf;
  if (pclose(p) != 0 || out.empty()) return {std::nan(""), std::nan("")};
  const Json j = Json::parse(out);
  return {j.value("seconds_per_trial", std::nan("")), j["j_comp"].value("median", std::nan(""))};
}

// Seconds per trial of tests/baselines/optimize_slsqp.py, 10 trials, seed 1 (run once per process).
double BaselineSecondsPerTrial() {
  static const double value = RunSlsqp(10, 1).first;
  return value;
}

// The bench sees only the public headers (internal::Quantile is the engine's).
double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n == 0 ? std::nan("") : (n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
}

// The per-trial ratio SLSQP / Ipopt in alternating rounds of the same invocation: each round
// times 10 Ipopt trials (seeded starts 10r..10r+9) and then 10 SLSQP trials (its generator
// seeded r+1), so both sides see the machine in the same state; the median, lowest and highest
// round ratio are printed (MODESHAPER_SLSQP_ROUNDS rounds, default 7), with both sides' median
// J_comp (equal or better J is the other half of issue 4's target).
void BM_IpoptVsSlsqp(benchmark::State& state) {
  const char* env = std::getenv("MODESHAPER_SLSQP_ROUNDS");
  const int rounds = env ? std::max(1, std::atoi(env)) : 7;
  constexpr int kTrials = 10;
  OptimizeSpec s = Read(Spec("tight", "strict", "ipopt"));
  auto b = MakeBackend(s.backend);
  std::vector<double> ratios, ours_ms, theirs_ms, ours_j, theirs_j;
  for (auto _ : state) {
    for (int r = 0; r < rounds; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int k = 0; k < kTrials; ++k)
        ours_j.push_back(Optimize(s.problem, *b, s.solver, RandomStart(s.problem, 1, r * kTrials + k), JobContext()).figures.j_comp);
      const double ours = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / kTrials;
      const auto [theirs, j] = RunSlsqp(kTrials, r + 1);
      ours_ms.push_back(ours * 1e3);
      theirs_ms.push_back(theirs * 1e3);
      theirs_j.push_back(j);
      ratios.push_back(theirs / ours);
    }
  }
  state.counters["ratio_median"] = Median(ratios);
  state.counters["ratio_min"] = *std::min_element(ratios.begin(), ratios.end());
  state.counters["ratio_max"] = *std::max_element(ratios.begin(), ratios.end());
  state.counters["ipopt_ms_per_trial"] = Median(ours_ms);
  state.counters["slsqp_ms_per_trial"] = Median(theirs_ms);
  state.counters["ipopt_j_median"] = Median(ours_j);
  state.counters["slsqp_j_median_of_rounds"] = Median(theirs_j);
}
BENCHMARK(BM_IpoptVsSlsqp)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

void BM_Trial(benchmark::State& state, const std::string& backend) {
  OptimizeSpec s = Read(Spec("tight", "strict", backend));
  auto b = MakeBackend(s.backend);
  int k = 0;
  double j = 0;
  for (auto _ : state) {
    const TrialResult t = Optimize(s.problem, *b, s.solver, RandomStart(s.problem, 1, k++), JobContext());
    j += t.figures.j_comp;
    benchmark::DoNotOptimize(t.figures.j_comp);
  }
  state.counters["mean_j_comp"] = j / static_cast<double>(k);
  const double baseline = BaselineSecondsPerTrial();
  state.counters["slsqp_s_per_trial"] = baseline;
  state.counters["speedup_vs_slsqp"] = benchmark::Counter(baseline * static_cast<double>(k), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_Trial, ipopt, std::string("ipopt"))->Unit(benchmark::kMillisecond)->Iterations(10)->UseRealTime();
BENCHMARK_CAPTURE(BM_Trial, pattern_search, std::string("pattern_search"))->Unit(benchmark::kMillisecond)->Iterations(10)->UseRealTime();
BENCHMARK_CAPTURE(BM_Trial, cobyla, std::string("cobyla"))->Unit(benchmark::kMillisecond)->Iterations(10)->UseRealTime();

void BM_Study2x2x2(benchmark::State& state) {
  const char* env = std::getenv("MODESHAPER_OPTIMIZE_BENCH_TRIALS");
  const int trials = env ? std::atoi(env) : 100;
  for (auto _ : state) {
    for (const char* f : {"strict", "relaxed"})
      for (const char* be : {"ipopt", "pattern_search"})
        for (const char* preset : {"tight", "loose"}) {
          OptimizeSpec s = Read(Spec(preset, f, be));
          StudyOptions st;
          st.random_trials = trials;
          st.threads = 2;
          auto b = MakeBackend(s.backend);
          benchmark::DoNotOptimize(MonteCarlo(s.problem, *b, s.solver, st, JobContext()).summary.j_median);
        }
  }
  state.counters["trials"] = 8.0 * trials;
  state.counters["slsqp_s_for_same_count"] = BaselineSecondsPerTrial() * 8.0 * trials;
}
BENCHMARK(BM_Study2x2x2)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime()->MeasureProcessCPUTime();

// One row of the study (MODESHAPER_OPTIMIZE_BENCH_TRIALS trials, 2 threads), with the quality
// figures of docs/experiments/chapter6_monte_carlo.md as counters; CPU time is the process'.
void BM_StudyRow(benchmark::State& state, const std::string& formulation, const std::string& backend,
                 const std::string& preset) {
  const char* env = std::getenv("MODESHAPER_OPTIMIZE_BENCH_TRIALS");
  const int trials = env ? std::atoi(env) : 100;
  OptimizeSpec s = Read(Spec(preset, formulation, backend));
  // MODESHAPER_OPTIMIZE_BENCH_STALL="K,tol" overrides the pattern search's stall rule.
  if (const char* stall = std::getenv("MODESHAPER_OPTIMIZE_BENCH_STALL")) {
    int iterations = 0;
    double tolerance = 0;
    if (std::sscanf(stall, "%d,%lf", &iterations, &tolerance) == 2) {
      s.solver.pattern.stall_iterations = iterations;
      s.solver.pattern.stall_tolerance = tolerance;
    }
  }
  // MODESHAPER_OPTIMIZE_BENCH_INDEPENDENCE=eps sets relaxed.independence (0 = off).
  if (const char* ind = std::getenv("MODESHAPER_OPTIMIZE_BENCH_INDEPENDENCE")) s.problem.relaxed_independence = std::atof(ind);
  StudyOptions st;
  st.random_trials = trials;
  st.threads = 2;
  auto b = MakeBackend(s.backend);
  StudySummary sum;
  int not_converged = 0, backend_not_converged = 0, phi_not_met = 0;
  auto short_of = [](SolveStatus x) { return x == SolveStatus::kIterationLimit || x == SolveStatus::kInfeasible; };
  for (auto _ : state) {
    const StudyResult r = MonteCarlo(s.problem, *b, s.solver, st, JobContext());
    sum = r.summary;
    for (const auto& t : r.trials) {
      not_converged += short_of(t.status);  // the trial's status (the returned design)
      backend_not_converged += short_of(t.solve.status);  // the backend's, before the polish
      phi_not_met += t.status == SolveStatus::kPhiNotMet;
    }
  }
  state.counters["j_median"] = sum.j_median;
  state.counters["j_q1"] = sum.j_q1;
  state.counters["j_q3"] = sum.j_q3;
  state.counters["j_best"] = sum.j_min;
  state.counters["phi_met"] = sum.phi_met_fraction;
  state.counters["within_1pct"] = sum.within_best_fraction;
  state.counters["within_1pct_j"] = sum.within_best_j_fraction;
  state.counters["not_converged"] = not_converged;
  state.counters["phi_not_met"] = phi_not_met;
  state.counters["backend_not_converged"] = backend_not_converged;
  state.counters["evals_per_trial"] = static_cast<double>(sum.evaluations) / std::max(1, sum.trials);
}
#define MODESHAPER_STUDY_ROW(f, b, p)                                                                   \
  BENCHMARK_CAPTURE(BM_StudyRow, f##_##b##_##p, std::string(#f), std::string(#b), std::string(#p)) \
      ->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime()->MeasureProcessCPUTime()
MODESHAPER_STUDY_ROW(strict, ipopt, tight);
MODESHAPER_STUDY_ROW(strict, ipopt, loose);
MODESHAPER_STUDY_ROW(relaxed, ipopt, tight);
MODESHAPER_STUDY_ROW(relaxed, ipopt, loose);
MODESHAPER_STUDY_ROW(strict, pattern_search, tight);
MODESHAPER_STUDY_ROW(strict, pattern_search, loose);
MODESHAPER_STUDY_ROW(relaxed, pattern_search, tight);
MODESHAPER_STUDY_ROW(relaxed, pattern_search, loose);

}  // namespace
}  // namespace modeshaper::optimize
