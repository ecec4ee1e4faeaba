#pragma once
// Physical realisation of a closed-loop matrix (thesis ch. V table I, "future work"): given a
// target A~ and a physical plant model with bounds, find parameters and gains p with
// A~(p) = A~_target, choosing among the many such p by an objective, and report the residual,
// the active bounds and, when no bounded p reproduces the target, the closest one found.
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "modeshaper/models/plant_model.h"
#include "modeshaper/status.h"

namespace modeshaper::realize {

enum class Objective {
  kLeastGainEffort,  // min 1/2 sum K^2 (+ 1e-8 x least change as a tie-break on flat directions)
  kLeastChange,      // min 1/2 sum ((p - p_base) / max(|p_base|, 1))^2
};

struct RealizeProblem {
  const models::PlantModel* model = nullptr;
  Eigen::VectorXd base;            // base design (start, and the reference of kLeastChange)
  Eigen::VectorXd lower, upper;    // bounds per parameter
  Eigen::MatrixXd target;          // N x N
  Objective objective = Objective::kLeastGainEffort;
};

struct RealizeOptions {
  double tolerance = 1e-9;         // max |A~(p) - A~_target| for a realisation
  int max_iterations = 3000;       // Ipopt iterations per solve
};

struct ActiveBound {
  int parameter = 0;
  bool upper = false;
};

struct RealizeReport {
  SolveStatus status = SolveStatus::kNotSet;   // kConverged or kInfeasible (closest point)
  std::string message;
  Eigen::VectorXd parameters;
  Eigen::MatrixXd a;               // A~(parameters)
  double residual = 0;             // max |A~(p) - A~_target|
  double objective = 0;
  double gain_effort = 0;          // sum K^2
  std::vector<ActiveBound> active;
  std::vector<int> mismatched_fixed_entries;  // row-major entries no parameter moves that differ
  std::string ipopt_status;
  int iterations = 0;
};

RealizeReport Realize(const RealizeProblem& problem, const RealizeOptions& options);

}  // namespace modeshaper::realize
