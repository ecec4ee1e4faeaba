#pragma once
// The `optimize` job spec, parsed into the C++ types (two stages, as everywhere: reading only
// validates; nothing here solves). Exposed so that other kinds (e.g. a Pareto sweep over phi)
// can read the same fields.
#include "modeshaper/io/reader.h"
#include "modeshaper/optimize/optimize.h"

namespace modeshaper::optimize {

struct OptimizeSpec {
  OptimizeProblem problem;
  BackendKind backend = BackendKind::kPatternSearch;
  SolverOptions solver;
  StudyOptions study;          // seed and threads come from the job's options
  int reference_state = 0;     // diagnostics, 0-based
  bool report_trials = true;
};

// Throws JobError naming the offending field under spec.path().
OptimizeSpec ReadOptimizeSpec(const Reader& spec);

// Table II of the thesis: tight bounds per parameter group (mass, length, inertia, spring,
// gain); loose = the same lower bounds and no upper bounds, starts still drawn from the tight
// ranges.
struct GroupBound {
  double lower, upper;
};
const std::vector<std::pair<std::string, GroupBound>>& TightBounds();
// "mass", "length", "inertia", "spring", "damper", "gain", "entry" (affine) or "other".
std::string ParameterGroup(const models::Parameter& p);

}  // namespace modeshaper::optimize
