#pragma once
// Factories of the concrete backends (one file each).
#include <memory>
#include <random>
#include <vector>

#include "modeshaper/optimize/backend.h"

namespace modeshaper::optimize::internal {

std::unique_ptr<Backend> MakeIpoptBackend();
std::unique_ptr<Backend> MakePatternSearch();
std::unique_ptr<Backend> MakeCobylaBackend();

// Pattern search's 2n positive spanning set [B, -B] (n x 2n): B the identity (kGps2N) or a
// random Householder reflection I - 2 v v^T / |v|^2 (orthonormal; the MADS polls). With
// `near_bound` (kMadsConforming: the polled variables within one mesh step of a bound) v is zero
// at those variables, so their e_i stay columns of B and the random basis spans the others.
Eigen::MatrixXd PollDirections(int n, PatternSearchOptions::Poll poll, std::mt19937_64* rng,
                               const std::vector<char>* near_bound = nullptr);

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
