#pragma once
// Least squares with linear inequality constraints, by the Lawson-Hanson reduction
// LSI -> LDP -> NNLS ("Solving Least Squares Problems", ch. 23). One small exact active-set solver
// serves inverse kinematics (each Gauss-Newton step with the linearised ground constraint) and
// inverse dynamics (eq. 14). Chosen over Ipopt because the problems are small, dense and convex,
// the active set is warm and exact, and it keeps this module free of optional dependencies.
#include <vector>

#include <Eigen/Dense>

#include "modeshaper/status.h"

namespace modeshaper::caterpillar {

struct LsiResult {
  SolveStatus status = SolveStatus::kNotSet;
  Eigen::VectorXd x;
  int active = 0;          // inequality constraints holding with equality
  int iterations = 0;      // NNLS iterations
};

// min ||w||_2 over w >= 0 of ||A w - b||.
LsiResult NonNegativeLeastSquares(const Eigen::MatrixXd& a, const Eigen::VectorXd& b);

// min ||E x - f|| subject to G x >= h. E must have full column rank (kSingular otherwise);
// kInfeasible when no x satisfies the constraints.
LsiResult InequalityLeastSquares(const Eigen::MatrixXd& e, const Eigen::VectorXd& f,
                                 const Eigen::MatrixXd& g, const Eigen::VectorXd& h);

}  // namespace modeshaper::caterpillar
