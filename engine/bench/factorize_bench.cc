// factorize on random mass chains (forces on the first and last mass) of N states: element
// selection + rank check + Newton. BM_Factorize{DenseQr,SparseLu} start from the kind's default
// (the projection of X L X^-1 onto the structure, here the root: the structure contains
// A~_true); BM_FactorizeSparseLuNominal from the nominal design, far from it. Counters: unknowns
// (2N^2 + 2N), iterations (newton_iterations: all steps; newton_steps / lm_steps: accepted
// Newton and Levenberg-Marquardt steps), converged, fill_pivoted, peak resident memory
// (getrusage, kB).
#include <sys/resource.h>

#include <benchmark/benchmark.h>

#include "modeshaper/assign/case_studies.h"

namespace {

using modeshaper::assign::Factorize;
using modeshaper::assign::FactorizeOptions;
using modeshaper::assign::LinearSolver;

void Run(benchmark::State& state, LinearSolver solver, bool nominal_start) {
  const int n = static_cast<int>(state.range(0));
  auto c = modeshaper::assign::RandomMassChain(n, 17);
  if (!nominal_start) c.problem.initial_a.resize(0, 0);
  FactorizeOptions o;
  o.linear_solver = solver;
  int iterations = 0, newton_steps = 0, lm_steps = 0;
  bool converged = true, pivoted = false;
  for (auto _ : state) {
    const auto r = Factorize(c.problem, o);
    iterations = static_cast<int>(r.iterations.size());
    converged = converged && r.status == modeshaper::SolveStatus::kConverged;
    pivoted = r.fill_pivoted;
    newton_steps = r.newton_steps;
    lm_steps = r.lm_steps;
  }
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  state.counters["unknowns"] = 2.0 * n * n + 2.0 * n;
  state.counters["newton_iterations"] = iterations;
  state.counters["converged"] = converged ? 1 : 0;
  state.counters["newton_steps"] = newton_steps;
  state.counters["lm_steps"] = lm_steps;
  state.counters["fill_pivoted"] = pivoted ? 1 : 0;
  state.counters["peak_rss_kB"] = static_cast<double>(u.ru_maxrss);
}

void BM_FactorizeDenseQr(benchmark::State& s) { Run(s, LinearSolver::kDenseQr, false); }
void BM_FactorizeSparseLu(benchmark::State& s) { Run(s, LinearSolver::kSparseLu, false); }
void BM_FactorizeSparseLuNominal(benchmark::State& s) { Run(s, LinearSolver::kSparseLu, true); }

BENCHMARK(BM_FactorizeDenseQr)->Arg(6)->Arg(20)->Arg(50)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_FactorizeSparseLu)->Arg(6)->Arg(20)->Arg(50)->Arg(100)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_FactorizeSparseLuNominal)->Arg(6)->Arg(20)->Arg(50)->Arg(100)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
