#pragma once
// Linear algebra of the Newton iteration: rank-revealing sparse QR (SuiteSparse SPQR), sparse
// LU (UMFPACK) and dense QR (Eigen), behind one interface that says which one ran.
#include <string>

#include <Eigen/Dense>
#include <Eigen/Sparse>

#include "modeshaper/assign/factorize.h"

namespace modeshaper::assign {

using SparseMatrix = Eigen::SparseMatrix<double>;

struct RankInfo {
  Eigen::Index rank = 0;
  double tolerance = 0;  // absolute tolerance SPQR used
};

// Numerical rank of a (m x n) by SPQR with tol = relative * largest column 2-norm.
RankInfo SparseQrRank(const SparseMatrix& a, double relative);

// Least-squares solution of j x = b (j square or tall, full column rank expected).
// rank_tolerance <= 0 takes each solver's default (round-off level) threshold.
struct LinearSolve {
  bool ok = false;
  LinearSolver used = LinearSolver::kAuto;
  Eigen::VectorXd x;
};
LinearSolve SolveLinear(const SparseMatrix& j, const Eigen::VectorXd& b, LinearSolver method,
                        double rank_tolerance);

}  // namespace modeshaper::assign
