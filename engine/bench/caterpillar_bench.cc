// End-to-end chapter II analysis of a 354-frame, 13-marker, 12-link trial (the thesis' trial size):
// inverse kinematics of every frame, then inverse dynamics (quasi-static, or dynamic with
// smoothed accelerations).
#include <benchmark/benchmark.h>

#include "modeshaper/caterpillar/synthetic.h"
#include "modeshaper/caterpillar/trial.h"

namespace modeshaper::caterpillar {
namespace {

const Crawl& Trial354() {
  static const Crawl c = [] {
    CrawlOptions o;
    o.marker_noise = 5e-5;
    return GenerateCrawl(ManducaModel(), o, IdOptions{});
  }();
  return c;
}

void BM_InverseKinematics354(benchmark::State& state) {
  const CaterpillarModel m = ManducaModel();
  const Crawl& c = Trial354();
  for (auto _ : state) benchmark::DoNotOptimize(SolveTrial(m, c.trial.markers, IkOptions{}));
  state.SetItemsProcessed(state.iterations() * c.trial.Frames());
}
BENCHMARK(BM_InverseKinematics354)->Unit(benchmark::kMillisecond);

void BM_EndToEnd354(benchmark::State& state) {
  const CaterpillarModel m = ManducaModel();
  const Crawl& c = Trial354();
  IdOptions o;
  o.mode = state.range(0) ? DynamicsMode::kDynamic : DynamicsMode::kQuasiStatic;
  for (auto _ : state) {
    const std::vector<IkFrame> ik = SolveTrial(m, c.trial.markers, IkOptions{});
    const Kinematics k = KinematicsOf(m, c.trial, ik, SmoothingOptions{}, state.range(0) != 0);
    benchmark::DoNotOptimize(SolveDynamics(m, c.trial, k, o));
  }
  state.SetItemsProcessed(state.iterations() * c.trial.Frames());
}
BENCHMARK(BM_EndToEnd354)->Arg(0)->Arg(1)->ArgName("dynamic")->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace modeshaper::caterpillar
