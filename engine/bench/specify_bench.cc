// Benchmarks of `specify` (+ forcing) and of the exact LTI simulation, with a fixed-step RK4
// integrator as the baseline the closed form replaces. scripts/bench.py runs each case in its
// own process to record peak memory and prints the ratios.
#include <benchmark/benchmark.h>

#include <random>

#include "modeshaper/spec/specify.h"

namespace {

using namespace modeshaper;

spec::SpecifyProblem RandomProblem(int n) {
  std::mt19937 rng(42 + n);
  std::normal_distribution<double> g;
  spec::SpecifyProblem p;
  p.period = 3.0;
  p.zeta = 0.01;
  for (int i = 0; i < n; ++i) {
    spec::Trajectory tr;
    for (int k = 0; k < n + 3; ++k) tr.samples.push_back(g(rng));
    p.trajectories.push_back(tr);
  }
  return p;
}

void BM_SpecifyWithForcing(benchmark::State& state) {
  const spec::SpecifyProblem p = RandomProblem(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(spec::Specify(p));
  state.SetLabel("N=" + std::to_string(state.range(0)));
}
BENCHMARK(BM_SpecifyWithForcing)->Arg(6)->Arg(50)->Arg(200)->Unit(benchmark::kMillisecond);

// 20 periods at 50 samples per period from rest, exact forcing.
struct SimCase {
  spec::SpecifyResult r;
  sim::SinusoidalInput u;
  double duration, rate;
};

SimCase MakeSim(int n) {
  SimCase c{spec::Specify(RandomProblem(n)), {}, 0, 0};
  c.u = spec::ForcingInput(*c.r.exact, c.r.omega);
  c.duration = 20 * 3.0;
  c.rate = 50.0 / 3.0;
  return c;
}

void BM_SimulateClosedForm(benchmark::State& state) {
  const SimCase c = MakeSim(static_cast<int>(state.range(0)));
  const Eigen::VectorXd z0 = Eigen::VectorXd::Zero(c.r.states);
  for (auto _ : state) benchmark::DoNotOptimize(sim::SimulateLti(c.r.a, c.r.input_matrix, c.u, z0, c.duration, c.rate));
}
BENCHMARK(BM_SimulateClosedForm)->Arg(6)->Arg(50)->Arg(200)->Unit(benchmark::kMillisecond);

// Baseline: classical RK4 with 20 steps per output sample (about 1e-8 relative error here).
void BM_SimulateRk4Baseline(benchmark::State& state) {
  const SimCase c = MakeSim(static_cast<int>(state.range(0)));
  const Eigen::Index m = c.r.input_matrix.cols();
  const int samples = static_cast<int>(c.duration * c.rate) + 1;
  const int sub = 20;
  const double h = 1.0 / (c.rate * sub);
  for (auto _ : state) {
    Eigen::MatrixXd out(c.r.states, samples);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(c.r.states);
    double t = 0;
    auto f = [&](double tt, const Eigen::VectorXd& zz) {
      return Eigen::VectorXd(c.r.a * zz + c.r.input_matrix * sim::EvaluateInput(c.u, m, tt));
    };
    for (int k = 0; k < samples; ++k) {
      out.col(k) = z;
      for (int s = 0; s < sub; ++s) {
        const Eigen::VectorXd k1 = f(t, z), k2 = f(t + h / 2, z + h / 2 * k1), k3 = f(t + h / 2, z + h / 2 * k2),
                              k4 = f(t + h, z + h * k3);
        z += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
        t += h;
      }
    }
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_SimulateRk4Baseline)->Arg(6)->Arg(50)->Arg(200)->Unit(benchmark::kMillisecond);

}  // namespace
