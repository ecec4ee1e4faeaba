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
  Eigen::MatrixXcd r;
  ResidualInto(a, x, lambda, &r);
  return r;
}

void ResidualInto(const Eigen::MatrixXd& a, const Eigen::MatrixXcd& x, const Eigen::VectorXcd& lambda, Eigen::MatrixXcd* r) {
  // A~ is real: two real products instead of a complex one on a complex copy of A~.
  const Eigen::Index n = a.rows(), m = x.cols();
  thread_local Eigen::MatrixXd re, im;
  re.resize(n, m);
  im.resize(n, m);
  re.noalias() = a * x.real();
  im.noalias() = a * x.imag();
  r->resize(n, m);
  for (Eigen::Index j = 0; j < m; ++j)
    for (Eigen::Index i = 0; i < n; ++i) (*r)(i, j) = std::complex<double>(re(i, j), im(i, j)) - x(i, j) * lambda(j);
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

template <int N>
bool EigenvalueSolver::ComputeFixed(const Eigen::MatrixXd& a, Fixed<N>* f) {
  f->a = a;
  f->es.compute(f->a, false);
  if (f->es.info() != Eigen::Success) return false;
  values_ = f->es.eigenvalues();
  return true;
}

bool EigenvalueSolver::Compute(const Eigen::MatrixXd& a) {
  if (a.rows() == a.cols()) {
    switch (a.rows()) {
      case 2: return ComputeFixed(a, &f2_);
      case 4: return ComputeFixed(a, &f4_);
      case 6: return ComputeFixed(a, &f6_);
      case 8: return ComputeFixed(a, &f8_);
      default: break;
    }
  }
  dynamic_.compute(a, false);
  if (dynamic_.info() != Eigen::Success) return false;
  values_ = dynamic_.eigenvalues();
  return true;
}

EigenSplit SplitEigenvalues(const Eigen::VectorXcd& targets, const Eigen::VectorXcd& eigenvalues) {
  EigenSplit s;
  SplitEigenvaluesInto(targets, eigenvalues, &s);
  return s;
}

void SplitEigenvaluesInto(const Eigen::VectorXcd& targets, const Eigen::VectorXcd& eigenvalues, EigenSplit* s) {
  thread_local std::vector<char> used;
  used.assign(static_cast<std::size_t>(eigenvalues.size()), 0);
  s->specified.clear();
  s->unspecified.clear();
  if (targets.size() > 0) {
    thread_local AssignmentScratch assignment;
    MatchEigenvaluesInto(targets, eigenvalues, &assignment, &s->specified);
    for (int i : s->specified) used[static_cast<std::size_t>(i)] = 1;
  }
  for (Eigen::Index i = 0; i < eigenvalues.size(); ++i)
    if (!used[static_cast<std::size_t>(i)]) s->unspecified.push_back(static_cast<int>(i));
  // Descending real part, ties in index order: a stable insertion sort (std::stable_sort's
  // order for these few entries, without its temporary buffer).
  std::vector<int>& u = s->unspecified;
  for (std::size_t k = 1; k < u.size(); ++k) {
    const int key = u[k];
    std::size_t j = k;
    while (j > 0 && eigenvalues(key).real() > eigenvalues(u[j - 1]).real()) {
      u[j] = u[j - 1];
      --j;
    }
    u[j] = key;
  }
}

}  // namespace modeshaper::optimize::internal
