#pragma once
// Variable projection for the derivative-free backends (a pattern search "search step" in the
// sense of GPS/MADS theory, what MATLAB's SearchFcn allows): variables of the Nlp in which f has
// a closed-form minimiser given the others (as in variable projection, Golub & Pereyra). The
// backend polls the remaining variables only and sets these to their minimiser at its
// incumbents.
#include <memory>
#include <vector>

#include <Eigen/Dense>

#include "modeshaper/optimize/nlp.h"

namespace modeshaper::optimize::internal {

class VariableProjection {
 public:
  virtual ~VariableProjection() = default;
  // Indices into x of the projected variables, ascending; the backend does not poll them.
  const std::vector<int>& projected() const { return projected_; }
  // Overwrites x's projected variables with their minimiser given the others (within their
  // bounds); false when it cannot (x is left unchanged then). Not thread-safe: it caches the
  // last point's decomposition, so each solve makes its own.
  virtual bool Project(Eigen::VectorXd* x) const = 0;

 protected:
  std::vector<int> projected_;
};

// nullptr when the Nlp offers none. The relaxed formulation (eq. 92) in the Frobenius norm has
// one: each free eigenvector v_k enters f only through |(A~ - lambda_k I) v_k / |v_k||^2 (its
// own residual column; no constraint involves it), minimised by the right singular vector of
// A~ - lambda_k I for its smallest singular value. Not with relaxed.independence > 0: that
// constraint involves every v_k (and the minimisers of equal lambda_k coincide).
std::unique_ptr<VariableProjection> MakeVariableProjection(const Nlp& nlp);

}  // namespace modeshaper::optimize::internal
