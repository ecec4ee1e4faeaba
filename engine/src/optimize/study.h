#pragma once
#include "modeshaper/optimize/optimize.h"
#include "optimize/formulation.h"

namespace modeshaper::optimize::internal {

// A solve on a prepared Nlp (Monte Carlo shares one between its trials).
TrialResult Solve(const DesignNlp& nlp, const Backend& backend, const SolverOptions& options,
                  const Eigen::VectorXd& start, const JobContext& ctx);

// Linear-interpolation quantile (NumPy's default) of unsorted values.
double Quantile(std::vector<double> values, double q);

}  // namespace modeshaper::optimize::internal
