#pragma once
// Optimal assignment (Hungarian / Kuhn-Munkres with potentials, O(n^2 m)). Used to pair
// computed eigenvalues with specified ones by least total distance, never by sorting.
#include <vector>

#include <Eigen/Dense>

namespace modeshaper {

// cost is rows x cols with rows <= cols; returns for each row its column, minimising the sum.
std::vector<int> MinCostAssignment(const Eigen::MatrixXd& cost);

// Pairs each target with a distinct computed eigenvalue; returns the index into `computed`.
std::vector<int> MatchEigenvalues(const Eigen::VectorXcd& targets, const Eigen::VectorXcd& computed);

}  // namespace modeshaper
