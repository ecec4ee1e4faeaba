// Pattern-search rows of the ch. VI study with their status split (iteration limit, infeasible,
// phi not met, per raw status) as counters: BM_PatternRow/<formulation>_<preset>.
// MODESHAPER_PATTERN_BENCH_BACKEND (a JSON object, the spec's `backend`) overrides the backend
// options, e.g. '{"name": "pattern_search", "poll": "mads_orthogonal"}';
// MODESHAPER_OPTIMIZE_BENCH_TRIALS the number of trials (100); MODESHAPER_OPTIMIZE_BENCH_SEED the
// study's seed (1);
// MODESHAPER_PATTERN_BENCH_DUMP=DIR writes DIR/<formulation>_<preset>.txt, one line per trial
// (index, J_comp and f to 17 digits, status, raw status, evaluations, iterations), to compare
// two builds' trajectories trial by trial.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <numbers>
#include <string>
#include <variant>

#include "modeshaper/optimize/spec.h"

namespace modeshaper::optimize {
namespace {

void BM_PatternRow(benchmark::State& state, const std::string& formulation, const std::string& preset) {
  const char* env = std::getenv("MODESHAPER_OPTIMIZE_BENCH_TRIALS");
  const int trials = env ? std::atoi(env) : 100;
  Json backend = "pattern_search";
  if (const char* b = std::getenv("MODESHAPER_PATTERN_BENCH_BACKEND")) backend = Json::parse(b);
  const double c = std::cos(std::numbers::pi / 4);
  const Json spec = {{"model", {{"type", "pendulum_chain"}, {"links", 3}, {"actuated", {1, 2}}}},
                     {"targets", {{{"eigenvalue", {-0.1, std::numbers::pi / 2}}, {"positions", {{1, 0}, {c, c}, {0, 1}}}}}},
                     {"phi", -0.4},
                     {"formulation", formulation},
                     {"backend", backend},
                     {"bounds", {{"preset", preset}}}};
  const OptimizeSpec s = ReadOptimizeSpec(Reader(spec, "/spec"));
  StudyOptions st;
  st.random_trials = trials;
  st.threads = 2;
  if (const char* seed = std::getenv("MODESHAPER_OPTIMIZE_BENCH_SEED")) st.seed = std::strtoull(seed, nullptr, 10);
  auto b = MakeBackend(s.backend);
  StudyResult r;
  for (auto _ : state) r = MonteCarlo(s.problem, *b, s.solver, st, JobContext());
  std::map<std::string, int> raw, status;
  double iterations = 0, successful_polls = 0, model_searches = 0, model_successes = 0;
  for (const auto& t : r.trials) {
    iterations += t.solve.iterations;
    if (const auto* d = std::get_if<PatternSearchDetails>(&t.solve.details)) {
      successful_polls += d->successful_polls;
      model_searches += d->model_searches;
      model_successes += d->model_successes;
    }
    ++raw[t.solve.raw_status];
    ++status[std::string(ToString(t.status))];
  }
  state.counters["j_median"] = r.summary.j_median;
  state.counters["j_q1"] = r.summary.j_q1;
  state.counters["j_q3"] = r.summary.j_q3;
  state.counters["j_best"] = r.summary.j_min;
  state.counters["phi_met"] = r.summary.phi_met_fraction;
  state.counters["within_1pct"] = r.summary.within_best_fraction;
  state.counters["within_1pct_j"] = r.summary.within_best_j_fraction;
  const double per = 1.0 / std::max<std::size_t>(1, r.trials.size());
  state.counters["iters_per_trial"] = iterations * per;
  state.counters["polls_ok_per_trial"] = successful_polls * per;
  state.counters["searches_per_trial"] = model_searches * per;
  state.counters["search_ok_per_trial"] = model_successes * per;
  state.counters["evals_per_trial"] = static_cast<double>(r.summary.evaluations) / std::max(1, r.summary.trials);
  if (const char* dir = std::getenv("MODESHAPER_PATTERN_BENCH_DUMP")) {
    const std::string path = std::string(dir) + "/" + formulation + "_" + preset + ".txt";
    if (FILE* out = std::fopen(path.c_str(), "w")) {
      for (std::size_t i = 0; i < r.trials.size(); ++i) {
        const TrialResult& t = r.trials[i];
        std::fprintf(out, "%zu %.17g %.17g %s %s %d %d\n", i, t.figures.j_comp, t.solve.f, std::string(ToString(t.status)).c_str(),
                     t.solve.raw_status.c_str(), t.solve.evaluations, t.solve.iterations);
      }
      std::fclose(out);
    }
  }
  for (const auto& [k, v] : raw) state.counters["raw_" + k] = v;
  for (const auto& [k, v] : status) state.counters["st_" + k] = v;
}
#define MODESHAPER_PATTERN_ROW(f, p)                                                    \
  BENCHMARK_CAPTURE(BM_PatternRow, f##_##p, std::string(#f), std::string(#p))          \
      ->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime()->MeasureProcessCPUTime()
MODESHAPER_PATTERN_ROW(strict, tight);
MODESHAPER_PATTERN_ROW(strict, loose);
MODESHAPER_PATTERN_ROW(relaxed, tight);
MODESHAPER_PATTERN_ROW(relaxed, loose);

}  // namespace
}  // namespace modeshaper::optimize
