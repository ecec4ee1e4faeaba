#pragma once
// The eigenstate residual R = A~X - X Lambda (eq. 29 / 90 / 91), its norms (appendix B), and
// the eigen-decomposition pieces the formulations share.
#include <Eigen/Dense>

#include "modeshaper/optimize/problem.h"

namespace modeshaper::optimize::internal {

// X~ (N x m) and Lambda~ (diagonal, m) of the targets.
struct TargetMatrices {
  Eigen::MatrixXcd x;
  Eigen::VectorXcd lambda;
};
TargetMatrices Targets(const OptimizeProblem& p);

Eigen::MatrixXcd Residual(const Eigen::MatrixXd& a, const Eigen::MatrixXcd& x, const Eigen::VectorXcd& lambda);
// The same residual into *r, reusing its storage and per-thread scratch (no allocation once
// the sizes are warm; same arithmetic, so the same bits).
void ResidualInto(const Eigen::MatrixXd& a, const Eigen::MatrixXcd& x, const Eigen::VectorXcd& lambda, Eigen::MatrixXcd* r);
double MatrixNorm(const Eigen::MatrixXcd& r, Norm norm);
// For f = norm(R)^2 / 2: G with df = Re sum conj(G) .* dR (Frobenius: R; 2: sigma u v^H).
Eigen::MatrixXcd HalfSquareGradient(const Eigen::MatrixXcd& r, Norm norm);
// df/dA~ (N x N, real) for dR = dA~ X.
Eigen::MatrixXd GradientInA(const Eigen::MatrixXcd& g, const Eigen::MatrixXcd& x);

// Eigenvalues of a real square matrix, without eigenvectors, reusable across calls (no
// allocation once warm). Orders 2, 4, 6 and 8 (the pendulum and mass chains up to four bodies)
// run Eigen's solver on fixed-size matrices: the same Hessenberg and Francis QR steps, so the
// same eigenvalues bit for bit (tested), with compile-time loop bounds and the storage inline;
// a 6 x 6 solve took 2.6 instead of 3.8 us on this machine. Other orders use the dynamic one.
class EigenvalueSolver {
 public:
  // false when the QR iteration did not converge (values() is then not to be read).
  bool Compute(const Eigen::MatrixXd& a);
  const Eigen::VectorXcd& values() const { return values_; }

 private:
  template <int N>
  struct Fixed {
    Eigen::Matrix<double, N, N> a;
    Eigen::EigenSolver<Eigen::Matrix<double, N, N>> es;
  };
  template <int N>
  bool ComputeFixed(const Eigen::MatrixXd& a, Fixed<N>* f);

  Fixed<2> f2_;
  Fixed<4> f4_;
  Fixed<6> f6_;
  Fixed<8> f8_;
  Eigen::EigenSolver<Eigen::MatrixXd> dynamic_;
  Eigen::VectorXcd values_;
};

// Splits computed eigenvalues into the specified ones (paired with the targets by optimal
// assignment) and the rest, the latter ordered by descending real part.
struct EigenSplit {
  std::vector<int> specified;    // specified[k]: index into eigenvalues paired with target k
  std::vector<int> unspecified;  // descending real part
};
EigenSplit SplitEigenvalues(const Eigen::VectorXcd& targets, const Eigen::VectorXcd& eigenvalues);
// The same split into *s, reusing its vectors and per-thread scratch for the assignment (the
// evaluation's path: no allocation once warm).
void SplitEigenvaluesInto(const Eigen::VectorXcd& targets, const Eigen::VectorXcd& eigenvalues, EigenSplit* s);

}  // namespace modeshaper::optimize::internal
