#pragma once
// J1-J2 fronts (thesis app. F, figs. 37-38) by the epsilon-constraint method: the bound phi on
// J2 = max Re over the unspecified eigenvalues is swept from loose to tight; each point is the
// strict or relaxed optimisation (ch. VI) at that phi, warm-started from the neighbouring
// point's design (plus optional random restarts), over the optimize backends.
#include <vector>

#include "modeshaper/optimize/optimize.h"

namespace modeshaper::pareto {

struct FrontPoint {
  double phi = 0;
  optimize::TrialResult best;   // least J1 among the point's starts that meet phi (else least J1)
  int starts = 0;
  bool dominated = false;       // another point has J1 and J2 both no worse, one better
};

struct SweepOptions {
  std::vector<double> phis;     // any order; swept from the largest (loosest) to the smallest
  int first_random_starts = 8;  // Monte Carlo starts at the loosest point
  int restarts_per_point = 0;   // extra random starts at every later point
  bool warm_start = true;
};

std::vector<FrontPoint> Sweep(const optimize::OptimizeProblem& problem, const optimize::Backend& backend,
                              const optimize::SolverOptions& solver, const SweepOptions& sweep,
                              std::uint64_t seed, int threads, const JobContext& ctx);

// Marks the points dominated in (J1, J2) among those that met their phi.
void MarkDominated(std::vector<FrontPoint>* front);

}  // namespace modeshaper::pareto
