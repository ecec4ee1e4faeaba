#include "optimize/residual.h"

#include <algorithm>
#include <numeric>

#include <Eigen/SVD>

#include "modeshaper/assignment.h"

namespace modeshaper::optimize::internal {

TargetMatrices Targets(const OptimizeProblem& p) {
  const auto n = static_cast<Eigen::Index>(p.model->states());
  const auto m = static_cast<Eigen::Index>(p.targets.size());
  TargetMatrices t{Eigen::MatrixXcd(n, m), Eigen::VectorXcd(m)};
  for (Eigen::Index k = 0; k < m; ++k) {
    t.x.col(k) = p.targets[static_cast<std::size_t>(k)].eigenvector;
    t.lambda(k) = p.targets[static_cast<std::size_t>(k)].eigenvalue;
  }
  return t;
}

Eigen::MatrixXcd Residual(const Eigen::MatrixXd& a, const Eigen::MatrixXcd& x, const Eigen::VectorXcd& lambda) {
  // A~ is real: two real products instead of a complex one on a complex copy of A~.
  const Eigen::Index n = a.rows(), m = x.cols();
  Eigen::MatrixXd re(n, m), im(n, m);
  re.noalias() = a * x.real();
  im.noalias() = a * x.imag();
  Eigen::MatrixXcd r(n, m);
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index i = 0; i < n; ++i) r(i, j) = std::complex<double>(re(i, j), im(i, j)) - x(i, j) * lambda(j);
  return r;
}

double MatrixNorm(const Eigen::MatrixXcd& r, Norm norm) {
  if (r.size() == 0) return 0;
  switch (norm) {
    case Norm::kFrobenius: return r.norm();
    case Norm::kOne: return r.cwiseAbs().colwise().sum().maxCoeff();     // largest column sum
    case Norm::kInfinity: return r.cwiseAbs().rowwise().sum().maxCoeff(); // largest row sum
    case Norm::kTwo: return Eigen::JacobiSVD<Eigen::MatrixXcd>(r).singularValues()(0);
  }
  return 0;
}

Eigen::MatrixXcd HalfSquareGradient(const Eigen::MatrixXcd& r, Norm norm) {
  if (norm == Norm::kTwo) {
    Eigen::JacobiSVD<Eigen::MatrixXcd> svd(r, Eigen::ComputeThinU | Eigen::ComputeThinV);
    // d(sigma^2/2) = sigma Re(u^H dR v)
    return svd.singularValues()(0) * svd.matrixU().col(0) * svd.matrixV().col(0).adjoint();
  }
  return r;  // Frobenius; the non-smooth norms never ask for derivatives
}

Eigen::MatrixXd GradientInA(const Eigen::MatrixXcd& g, const Eigen::MatrixXcd& x) {
  // df = Re sum_ij conj(G_ij) sum_b dA_ib X_bj  =>  df/dA_ib = Re (conj(G) X^T)_ib
  return (g.conjugate() * x.transpose()).real();
}

EigenSplit SplitEigenvalues(const Eigen::VectorXcd& targets, const Eigen::VectorXcd& eigenvalues) {
  EigenSplit s;
  std::vector<char> used(static_cast<std::size_t>(eigenvalues.size()), 0);
  if (targets.size() > 0) {
    s.specified = MatchEigenvalues(targets, eigenvalues);
    for (int i : s.specified) used[static_cast<std::size_t>(i)] = 1;
  }
  for (Eigen::Index i = 0; i < eigenvalues.size(); ++i)
    if (!used[static_cast<std::size_t>(i)]) s.unspecified.push_back(static_cast<int>(i));
  std::stable_sort(s.unspecified.begin(), s.unspecified.end(),
                   [&](int a, int b) { return eigenvalues(a).real() > eigenvalues(b).real(); });
  return s;
}

}  // namespace modeshaper::optimize::internal
