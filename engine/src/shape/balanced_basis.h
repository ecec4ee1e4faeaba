#pragma once
// Matroid intersection of a linear matroid (the columns of a constraint matrix) with a partition
// matroid (at most capacity[b] chosen columns in block b): finds a basis of the column matroid
// that respects the capacities, or the largest common independent set when none does. This is
// the exact solver behind eq. 113: a column is an entry of A~, a block is a row of A~, and a
// basis is a choice of one pivot entry per independent constraint.
//
// Augmenting paths follow Edmonds' algorithm (Schrijver, Combinatorial Optimization, thm. 41.2):
// shortest paths in the exchange graph keep both independences. The linear matroid is kept as a
// Gauss-Jordan form G of the constraint matrix in which every chosen column is a unit vector in
// its own pivot row, so that "I - y + z is independent" reads off G(pivot_row(y), z) != 0.
#include <vector>

#include <Eigen/Dense>

namespace modeshaper::shape::internal {

class BalancedBasis {
 public:
  // `matrix`: r x n with independent rows; `block[j]`: block of column j in [0, blocks).
  BalancedBasis(Eigen::MatrixXd matrix, std::vector<int> block, int blocks, double tolerance);

  // Augments the current set under `capacity` (per block) until it is a basis or no augmenting
  // path exists. Capacities may only grow between calls. Returns true on a basis.
  bool Grow(const std::vector<int>& capacity);

  int rank() const { return static_cast<int>(g_.rows()); }
  const std::vector<int>& chosen() const { return chosen_; }  // pivot column of each chosen
  std::vector<int> Load() const;                               // chosen columns per block
  int augmentations() const { return augmentations_; }
  // The Gauss-Jordan form: once Grow returned true, the chosen columns form an identity.
  const Eigen::MatrixXd& reduced() const { return g_; }
  int pivot_row(int column) const { return pivot_row_[static_cast<std::size_t>(column)]; }

 private:
  std::vector<int> ShortestPath(const std::vector<int>& capacity) const;
  void Augment(const std::vector<int>& path);
  void Pivot(int column);

  Eigen::MatrixXd g_;              // Gauss-Jordan form, rows x columns
  std::vector<int> block_;
  int blocks_;
  double tol_;
  std::vector<int> pivot_row_;     // per column: its pivot row, -1 when not chosen
  std::vector<int> row_owner_;     // per row: the column pivoted on it, -1 when free
  std::vector<int> chosen_;
  int augmentations_ = 0;
};

}  // namespace modeshaper::shape::internal
