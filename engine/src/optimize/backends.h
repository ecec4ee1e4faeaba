#pragma once
// Factories of the concrete backends (one file each).
#include <memory>

#include "modeshaper/optimize/backend.h"

namespace modeshaper::optimize::internal {

std::unique_ptr<Backend> MakeIpoptBackend();
std::unique_ptr<Backend> MakePatternSearch();
std::unique_ptr<Backend> MakeCobylaBackend();

// Caches the last evaluated point so that f, c and their derivatives share one
// eigen-decomposition (Ipopt's new_x protocol).
class PointCache {
 public:
  explicit PointCache(const Nlp& nlp) : nlp_(nlp) {}
  // nullptr when the point cannot be evaluated.
  const NlpPoint* Get(const Eigen::VectorXd& x, bool derivatives);
  int evaluations() const { return evaluations_; }

 private:
  const Nlp& nlp_;
  Eigen::VectorXd x_;
  NlpPoint point_;
  bool valid_ = false, has_derivatives_ = false, ok_ = false;
  int evaluations_ = 0;
};

}  // namespace modeshaper::optimize::internal
