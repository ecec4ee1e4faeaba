#pragma once
// Range of shapeability (thesis app. F, Corollary 1): inequality bounds that are active at a
// design hold their parameters fixed, which removes free parameters; the shapeability at the
// design then lies in [0, delta].
#include <vector>

#include <Eigen/Dense>

namespace modeshaper::shape::internal {

struct ActiveBound {
  int parameter = -1;
  bool upper = false;
  double value = 0;
  double limit = 0;
};

// A parameter is active when it sits within `tolerance` (relative to max(1, |limit|)) of a bound.
// `lower`/`upper` hold -inf/+inf where there is no bound.
std::vector<ActiveBound> ActiveBounds(const Eigen::VectorXd& design, const Eigen::VectorXd& lower,
                                      const Eigen::VectorXd& upper, double tolerance);

}  // namespace modeshaper::shape::internal
