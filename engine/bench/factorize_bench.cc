// factorize on random mass chains (forces on the first and last mass) of N states, from the
// nominal design: element selection + rank check + Newton. Counters: unknowns (2N^2 + 2N),
// Newton iterations, peak resident memory of the process so far (getrusage, kB).
#include <sys/resource.h>

#include <benchmark/benchmark.h>

#include "modeshaper/assign/case_studies.h"

namespace {

using modeshaper::assign::Factorize;
using modeshaper::assign::FactorizeOptions;
using modeshaper::assign::LinearSolver;

void Run(benchmark::State& state, LinearSolver solver) {
  const int n = static_cast<int>(state.range(0));
  const auto c = modeshaper::assign::RandomMassChain(n, 17);
  FactorizeOptions o;
  o.linear_solver = solver;
  int iterations = 0;
  bool converged = true;
  for (auto _ : state) {
    const auto r = Factorize(c.problem, o);
    iterations = static_cast<int>(r.iterations.size());
    converged = converged && r.status == modeshaper::SolveStatus::kConverged;
  }
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  state.counters["unknowns"] = 2.0 * n * n + 2.0 * n;
  state.counters["newton_iterations"] = iterations;
  state.counters["converged"] = converged ? 1 : 0;
  state.counters["peak_rss_kB"] = static_cast<double>(u.ru_maxrss);
}

void BM_FactorizeDenseQr(benchmark::State& s) { Run(s, LinearSolver::kDenseQr); }
void BM_FactorizeSparseLu(benchmark::State& s) { Run(s, LinearSolver::kSparseLu); }

BENCHMARK(BM_FactorizeDenseQr)->Arg(6)->Arg(20)->Arg(50)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_FactorizeSparseLu)->Arg(6)->Arg(20)->Arg(50)->Arg(100)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
