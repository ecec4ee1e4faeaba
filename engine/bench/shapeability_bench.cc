// delta (eq. 113) for large structures: n x n with `per_row` free entries per row, a few hundred
// constraints tying 2-4 rows each and some within-row ones (seeded, fixed for every run).
#include <random>

#include <benchmark/benchmark.h>

#include "modeshaper/shape/shapeability.h"

namespace {

using modeshaper::shape::RowInfo;
using modeshaper::shape::RowTreatment;
using modeshaper::shape::Structure;
using modeshaper::shape::StructureConstraint;

Structure Large(int n, int per_row, int cross_row, int within_row) {
  std::mt19937_64 rng(5);
  std::uniform_int_distribution<int> row(0, n - 1), slot(0, per_row - 1), span(2, 4);
  std::normal_distribution<double> coef;
  Structure s;
  s.states = n;
  s.rows.assign(static_cast<std::size_t>(n), RowInfo{"z", RowTreatment::kCounted, -1});
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < per_row; ++k) s.entries.emplace_back(i, (i + 7 * k) % n);
  auto entry = [&](int i) { return i * per_row + slot(rng); };
  for (int c = 0; c < cross_row; ++c) {
    StructureConstraint con;
    const int t = span(rng);
    for (int q = 0; q < t; ++q) con.terms.emplace_back(entry(row(rng)), coef(rng));
    s.constraints.push_back(con);
  }
  for (int c = 0; c < within_row; ++c) {
    StructureConstraint con;
    const int i = row(rng);
    con.terms = {{entry(i), coef(rng)}, {entry(i), coef(rng)}};
    s.constraints.push_back(con);
  }
  return s;
}

void BM_Delta(benchmark::State& state) {
  const Structure s = Large(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
                            static_cast<int>(state.range(2)), static_cast<int>(state.range(3)));
  int delta = 0, rank = 0, paths = 0;
  for (auto _ : state) {
    const auto rep = modeshaper::shape::Shapeability(s);
    delta = rep.delta;
    rank = rep.rank;
    paths = rep.augmentations;
    benchmark::DoNotOptimize(delta);
  }
  state.counters["delta"] = delta;
  state.counters["rank"] = rank;
  state.counters["augmenting_paths"] = paths;
}

// n, free entries per row, cross-row constraints, within-row constraints.
BENCHMARK(BM_Delta)->Args({50, 10, 100, 25})->Args({200, 20, 300, 100})->Args({200, 20, 600, 100})
    ->Unit(benchmark::kMillisecond);

}  // namespace
