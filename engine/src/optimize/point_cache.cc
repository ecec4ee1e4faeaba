#include "optimize/backends.h"

namespace modeshaper::optimize::internal {

const NlpPoint* PointCache::Get(const Eigen::VectorXd& x, bool derivatives) {
  const bool same = valid_ && x.size() == x_.size() && x == x_;
  if (!same || (derivatives && !has_derivatives_)) {
    x_ = x;
    ok_ = nlp_.Evaluate(x, derivatives, &point_);
    valid_ = true;
    has_derivatives_ = derivatives;
    ++evaluations_;
  }
  return ok_ ? &point_ : nullptr;
}

}  // namespace modeshaper::optimize::internal
