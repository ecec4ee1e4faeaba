#pragma once
// Optimal assignment (Hungarian / Kuhn-Munkres with potentials, O(n^2 m)). Used to pair
// computed eigenvalues with specified ones by least total distance, never by sorting.
#include <vector>

#include <Eigen/Dense>

namespace modeshaper {

// Working storage of the assignment, reusable across calls (hot paths keep one per thread, so
// a call allocates nothing once the sizes have been seen).
struct AssignmentScratch {
  Eigen::MatrixXd cost;  // MatchEigenvaluesInto's cost matrix
  std::vector<double> u, v, minv;
  std::vector<int> p, way;
  std::vector<char> used;
};

// cost is rows x cols with rows <= cols; returns for each row its column, minimising the sum.
std::vector<int> MinCostAssignment(const Eigen::MatrixXd& cost);
// The same, into `row_to_col`, with the working vectors in `scratch`.
void MinCostAssignmentInto(const Eigen::MatrixXd& cost, AssignmentScratch* scratch, std::vector<int>* row_to_col);

// Pairs each target with a distinct computed eigenvalue; returns the index into `computed`.
std::vector<int> MatchEigenvalues(const Eigen::VectorXcd& targets, const Eigen::VectorXcd& computed);
// The same, into `row_to_col`, with the cost matrix and working vectors in `scratch`.
void MatchEigenvaluesInto(const Eigen::VectorXcd& targets, const Eigen::VectorXcd& computed,
                          AssignmentScratch* scratch, std::vector<int>* row_to_col);

}  // namespace modeshaper
