#pragma once
// Gaussian elimination of constraint rows in the order given: which rows are independent, which
// are implied by earlier ones, and whether an implied row contradicts its right-hand side.
#include <vector>

#include <Eigen/Dense>

namespace modeshaper::shape::internal {

struct Elimination {
  Eigen::MatrixXd reduced;        // one row per independent input row, same row space
  std::vector<int> independent;   // input row of each reduced row
  std::vector<bool> redundant;    // per input row: a combination of the rows before it
  int inconsistent = -1;          // first redundant row whose right-hand side does not follow
  double inconsistent_residual = 0;
};

// Rows are scaled to unit max-abs coefficient before elimination; a residual below `tolerance`
// counts as zero. `rhs` may be empty (no consistency check).
Elimination EliminateInOrder(const Eigen::MatrixXd& rows, const Eigen::VectorXd& rhs, double tolerance);

}  // namespace modeshaper::shape::internal
