// Variable projection of the relaxed formulation's free eigenvectors (see the header).
#include "optimize/variable_projection.h"

#include <cmath>
#include <limits>

#include "optimize/formulation.h"

namespace modeshaper::optimize::internal {
namespace {

// Variables of a relaxed DesignNlp: [y (design), lambda_1..K, v_1 (N), ..., v_K (N)].
class FreeEigenvectorProjection : public VariableProjection {
 public:
  explicit FreeEigenvectorProjection(const DesignNlp& nlp)
      : nlp_(nlp), n_(nlp.problem().model->states()), k_(nlp.unspecified()),
        ny_(nlp.variables() - k_ * (1 + n_)) {
    for (int i = ny_ + k_; i < nlp.variables(); ++i) projected_.push_back(i);
  }

  bool Project(Eigen::VectorXd* x) const override {
    const Eigen::VectorXd y = x->head(ny_);
    const bool same_a = valid_ && y == y_;
    if (!same_a) {
      a_ = nlp_.problem().model->ClosedLoop(nlp_.ToParameters(*x));
      if (!a_.allFinite()) { valid_ = false; return false; }
      y_ = y;
      lambda_.setConstant(k_, std::numeric_limits<double>::quiet_NaN());
      v_.resize(n_, k_);
      valid_ = true;
    }
    for (int k = 0; k < k_; ++k) {
      const double lambda = (*x)(ny_ + k);
      if (same_a && lambda == lambda_(k)) continue;  // a poll along another variable
      Eigen::VectorXd s;
      if (!SmallestRightSingularVector(lambda, &s)) return false;
      v_.col(k) = s;
      lambda_(k) = lambda;
    }
    for (int k = 0; k < k_; ++k) {
      // f is invariant to v_k's scale and sign: the one with largest |entry| = 1 lies in the
      // [-1, 1]^N box; the sign nearest the current vector keeps the point continuous.
      Eigen::VectorXd s = v_.col(k) / v_.col(k).cwiseAbs().maxCoeff();
      if (s.dot(x->segment(ny_ + k_ + k * n_, n_)) < 0) s = -s;
      x->segment(ny_ + k_ + k * n_, n_) = s;
    }
    return true;
  }

 private:
  // Unit v minimising |(A - lambda I) v|: the eigenvector of M^T M's smallest eigenvalue (M =
  // A - lambda I). A Jacobi SVD of M cost ~4x more per state (relaxed loose study row +60 %
  // CPU, no better J); the squared form loses accuracy only near |M v| ~ sqrt(eps) |A|, which
  // the polish's full Gauss-Newton steps then finish. Up to 12 states on the stack.
  template <typename Matrix>
  bool Smallest(double lambda, Eigen::VectorXd* v) const {
    Matrix m = a_;
    m.diagonal().array() -= lambda;
    const Matrix mtm = m.transpose() * m;
    const Eigen::SelfAdjointEigenSolver<Matrix> es(mtm);
    if (es.info() != Eigen::Success || !es.eigenvectors().col(0).allFinite()) return false;
    *v = es.eigenvectors().col(0);
    return v->norm() > 0;
  }
  bool SmallestRightSingularVector(double lambda, Eigen::VectorXd* v) const {
    if (n_ <= 12) return Smallest<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 12, 12>>(lambda, v);
    return Smallest<Eigen::MatrixXd>(lambda, v);
  }

  const DesignNlp& nlp_;
  int n_, k_, ny_;
  // The last closed loop and free states (one projection serves one solve on one thread).
  mutable bool valid_ = false;
  mutable Eigen::VectorXd y_, lambda_;
  mutable Eigen::MatrixXd a_, v_;
};

}  // namespace

std::unique_ptr<VariableProjection> MakeVariableProjection(const Nlp& nlp) {
  const auto* d = dynamic_cast<const DesignNlp*>(&nlp);
  if (d == nullptr || d->problem().formulation != Formulation::kRelaxed || d->problem().norm != Norm::kFrobenius ||
      d->unspecified() == 0 || d->independence_row() >= 0)  // the independence constraint involves v_K
    return nullptr;
  return std::make_unique<FreeEigenvectorProjection>(*d);
}

}  // namespace modeshaper::optimize::internal
