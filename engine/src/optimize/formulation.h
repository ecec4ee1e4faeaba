#pragma once
// Strict (eq. 90) and relaxed (eq. 92) formulations as Nlps over the design variables left
// free by the model's linear equalities.
#include <cstdint>
#include <memory>

#include "modeshaper/optimize/nlp.h"
#include "modeshaper/optimize/problem.h"
#include "optimize/residual.h"

namespace modeshaper::optimize::internal {

// Design variables d = d0 + T y: the equalities g(A~) = 0 are eliminated by Gaussian
// elimination, y being the non-pivot design variables. The pivot (dependent) variables keep
// their bounds as linear constraints.
class DesignMap {
 public:
  // Throws JobError(kInconsistentConstraints, path) when the equalities contradict each other.
  DesignMap(const OptimizeProblem& p, const std::string& path);
  int reduced() const { return static_cast<int>(independent_.size()); }
  const std::vector<int>& independent() const { return independent_; }  // into p.design
  const std::vector<int>& dependent() const { return dependent_; }
  Eigen::VectorXd Design(const Eigen::VectorXd& y) const { return d0_ + t_ * y; }
  // The same into an existing vector (T y, then + d0: the same sums, IEEE addition commutes).
  void DesignInto(const Eigen::Ref<const Eigen::VectorXd>& y, Eigen::VectorXd* design) const {
    design->resize(t_.rows());
    design->noalias() = t_ * y;
    *design += d0_;
  }
  const Eigen::MatrixXd& t() const { return t_; }
  const Eigen::VectorXd& d0() const { return d0_; }
  // No equalities: T is the identity and d0 = 0 (the chain rule through T can be skipped).
  bool identity() const { return dependent_.empty(); }
  Eigen::VectorXd Reduce(const Eigen::VectorXd& design) const;  // the independent entries

 private:
  std::vector<int> independent_, dependent_;
  Eigen::VectorXd d0_;
  Eigen::MatrixXd t_;  // design x reduced
};

// Variables [y] (strict) or [y, lambda_K, v_K] (relaxed); constraints: dependent-variable
// bounds (linear), then for strict the unspecified real parts by descending order, for relaxed
// with relaxed_independence > 0 one more: log det(X^H X) >= log(independence) over the unit
// eigenvector columns X = [targets, free v_K].
class DesignNlp : public Nlp {
 public:
  DesignNlp(const OptimizeProblem& p, const std::string& path);

  int variables() const override { return static_cast<int>(lower_.size()); }
  int constraints() const override { return static_cast<int>(c_lower_.size()); }
  const Eigen::VectorXd& lower() const override { return lower_; }
  const Eigen::VectorXd& upper() const override { return upper_; }
  const Eigen::VectorXd& constraint_lower() const override { return c_lower_; }
  const Eigen::VectorXd& constraint_upper() const override { return c_upper_; }
  const Eigen::VectorXd& scale() const override { return scale_; }
  bool smooth() const override { return IsSmooth(problem_.norm); }
  bool Evaluate(const Eigen::VectorXd& x, bool derivatives, NlpPoint* out) const override;
  // J^2/2 in the Frobenius norm is half a squared residual (the 2-norm's is not).
  bool gauss_newton() const override { return problem_.norm == Norm::kFrobenius; }
  // Strict: the residual alone, without the eigen-decomposition the constraints need.
  bool EvaluateObjective(const Eigen::VectorXd& x, double* f) const override;
  // Whether this thread's last evaluation with derivatives was of this Nlp at x (Evaluate(x,
  // true) then returns that point without evaluating).
  bool HasDerivativePoint(const Eigen::VectorXd& x) const;

  // Nlp point for a full model parameter vector (relaxed: free eigenstates from A~ itself).
  Eigen::VectorXd FromParameters(const Eigen::VectorXd& full) const;
  Eigen::VectorXd ToParameters(const Eigen::VectorXd& x) const;
  const OptimizeProblem& problem() const { return problem_; }
  int unspecified() const { return unspecified_; }
  // Index of the relaxed independence constraint, -1 without it.
  int independence_row() const { return independence_row_; }

 private:
  bool EvaluatePoint(const Eigen::VectorXd& x, bool derivatives, NlpPoint* out) const;
  int LinearCount() const { return static_cast<int>(map_.dependent().size()); }
  // d f / d y for a gradient in A~ (N x N) via the model's exact d vec(A~)/dp.
  Eigen::VectorXd ChainToReduced(const Eigen::SparseMatrix<double>& jac, const Eigen::MatrixXd& w) const;
  // d vec(A~) / dy, N^2 x reduced (row-major vec), dense.
  Eigen::MatrixXd ReducedJacobian(const Eigen::SparseMatrix<double>& jac) const;
  // Gauss-Newton Hessian Re(Jr^H Jr) of |A~ Xs - Xs Ls|_F^2 / 2 in y, for dA~/dy = day.
  Eigen::MatrixXd GaussNewtonInY(const Eigen::MatrixXd& day, const Eigen::MatrixXcd& xs) const;
  // a = A~ at x; jacobian = d vec(A~)/dp, read only when derivatives is true.
  bool EvaluateStrict(const Eigen::MatrixXd& a, const Eigen::SparseMatrix<double>& jacobian, bool derivatives,
                      NlpPoint* out) const;
  bool EvaluateRelaxed(const Eigen::VectorXd& x, const Eigen::MatrixXd& a, const Eigen::SparseMatrix<double>& jacobian,
                       bool derivatives, NlpPoint* out) const;

  OptimizeProblem problem_;
  DesignMap map_;
  TargetMatrices targets_;
  int unspecified_ = 0;
  int independence_row_ = -1;
  Eigen::MatrixXcd unit_targets_;  // relaxed independence: the target columns normalised
  Eigen::VectorXd lower_, upper_, c_lower_, c_upper_, scale_;
  std::uint64_t id_;  // keys the per-thread closed-loop cache (formulation.cc)
};

}  // namespace modeshaper::optimize::internal
