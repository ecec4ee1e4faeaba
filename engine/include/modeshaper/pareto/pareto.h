#pragma once
// J1-J2 fronts (thesis app. F, figs. 37-38) by the epsilon-constraint method: the bound phi on
// J2 = max Re over the unspecified eigenvalues is swept from loose to tight; each point is the
// strict or relaxed optimisation (ch. VI) at that phi, warm-started from the neighbouring
// point's design (plus optional random restarts), over the optimize backends.
//
// Two properties of the exact fronts are kept by construction, so that too few starts cannot
// break them:
// * monotone in phi: a design that meets a tighter bound meets every looser one, so after the
//   loose-to-tight sweep a backward pass (tight to loose) restarts each point from its tighter
//   neighbour's design whenever that design is better, and keeps the better;
// * nested actuator sets: a smaller set's design with the extra gains at zero is a design of
//   the larger set with the same A~, so the caller passes it as a seed at the same phi; a seed is
//   kept as a candidate as it is, and also polished by a solve from it.
#include <string>
#include <vector>

#include "modeshaper/optimize/optimize.h"

namespace modeshaper::pareto {

// Where the best design of a point came from.
enum class Source { kRandom, kWarmStart, kSeed, kTighterPoint, kPolish };
std::string_view ToString(Source s);

struct FrontPoint {
  double phi = 0;
  optimize::TrialResult best;   // least J1 among the point's starts that meet phi (else least J1)
  Source source = Source::kRandom;
  int starts = 0;               // every solve run at this point (random, warm, seeds, passes)
  int random_starts = 0;        // of which random
  double random_j1_min = 0, random_j1_median = 0;  // over the random starts (NaN without any)
  double random_phi_met_fraction = 0;
  bool dominated = false;       // another point has J1 and J2 both no worse, one better
};

// A full parameter vector to start from (and keep as a candidate) at bound phi.
struct Seed {
  double phi = 0;
  Eigen::VectorXd parameters;
};

struct SweepOptions {
  std::vector<double> phis;     // any order; swept from the largest (loosest) to the smallest
  int first_random_starts = 8;  // Monte Carlo starts at the loosest point
  int restarts_per_point = 0;   // extra random starts at every later point
  bool warm_start = true;
  bool backward_pass = true;    // restart looser points from tighter ones (monotone in phi)
  int polish_rounds = 0;        // re-solves from each point's best while it improves
  std::vector<Seed> seeds;      // e.g. a nested actuator set's designs, extra gains at zero
};

std::vector<FrontPoint> Sweep(const optimize::OptimizeProblem& problem, const optimize::Backend& backend,
                              const optimize::SolverOptions& solver, const SweepOptions& sweep,
                              std::uint64_t seed, int threads, const JobContext& ctx);

// Prefers a design that met phi, then the least J1 (eq. 29).
bool Better(const optimize::TrialResult& a, const optimize::TrialResult& b);

// The start itself as a trial (no solve): what it achieves at problem.phi.
optimize::TrialResult Evaluate(const optimize::OptimizeProblem& problem, const Eigen::VectorXd& parameters);

// Marks the points dominated in (J1, J2) among those that met their phi.
void MarkDominated(std::vector<FrontPoint>* front);

// Largest J1 increase from a tighter to a looser bound among points that met their phi
// (0 when J1 never increases as phi loosens; fronts sorted or not).
double MonotoneViolation(const std::vector<FrontPoint>& front);

// Maps a design of model `from` onto model `to` when `to` contains `from` (same physical
// parameters by name; gains matched by description, absent ones at zero) and checks that
// both give the same A~ (relative 1e-12). Returns false, leaving *out alone, otherwise.
bool EmbedDesign(const models::PlantModel& from, const Eigen::VectorXd& p_from, const optimize::OptimizeProblem& to,
                 Eigen::VectorXd* out);

}  // namespace modeshaper::pareto
