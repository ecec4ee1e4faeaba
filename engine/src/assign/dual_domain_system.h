#pragma once
// The nonlinear system h(y) = 0 of eq. 63-79 over y = [lambda_re, lambda_im, x_re,1..N/2,
// x_im,1..N/2, gamma, a_1^T .. a_N^T] (eq. 68), with the directly defined unknowns flagged
// (b_direct, eq. 73) and eliminated (eq. 80-82), and its analytic sparse Jacobian (eq. 83).
//
// Equations, in order: for each mode k the real and imaginary parts of (A~ - lambda_k I) x_k
// (eq. 71; the conjugate modes give the conjugate equations and are not repeated), then
// |x_k|^2 - gamma_k^2 (eq. 79, per eigenvector), then the linear equalities (eq. 72).
#include <vector>

#include "assign/linear_solvers.h"

namespace modeshaper::assign {

class DualDomainSystem {
 public:
  DualDomainSystem(const AffineStructure& s, bool gamma_free);

  int n() const { return n_; }
  int size() const { return 2 * n_ * n_ + 2 * n_; }
  int modes() const { return n_ / 2; }
  // Indices into y (eq. 68).
  int LambdaRe(int k) const { return k; }
  int LambdaIm(int k) const { return n_ / 2 + k; }
  int XRe(int k, int i) const { return n_ + k * n_ + i; }
  int XIm(int k, int i) const { return n_ + (n_ / 2) * n_ + k * n_ + i; }
  int Gamma(int c) const { return n_ + n_ * n_ + c; }
  int Entry(int i, int j) const { return 2 * n_ + n_ * n_ + i * n_ + j; }

  bool direct(int index) const { return direct_[static_cast<std::size_t>(index)] != 0; }
  int direct_count() const;
  void SetDirect(int index, bool on);
  int column(int index) const { return column_[static_cast<std::size_t>(index)]; }
  int columns() const { return static_cast<int>(unknowns_.size()); }
  int equations() const { return n_ * n_ + n_ / 2 + static_cast<int>(s_.equality.rows()); }

  Eigen::MatrixXd A(const Eigen::VectorXd& y) const;
  Eigen::VectorXd Residual(const Eigen::VectorXd& y) const;
  SparseMatrix Jacobian(const Eigen::VectorXd& y) const;
  // y~ += alpha * delta over the unknowns.
  void Step(Eigen::VectorXd* y, const Eigen::VectorXd& delta, double alpha) const;

 private:
  void Renumber();

  const AffineStructure& s_;
  int n_;
  std::vector<char> direct_;
  std::vector<int> column_;     // y index -> y~ column, -1 when direct
  std::vector<int> unknowns_;   // y~ column -> y index
  std::vector<int> free_slot_;  // entry -> position in s_.free, -1 when fixed
  std::vector<std::vector<int>> column_rows_;  // rows i with A~(i, j) structurally nonzero
};

}  // namespace modeshaper::assign
