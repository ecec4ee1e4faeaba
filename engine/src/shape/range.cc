#include "shape/range.h"

#include <algorithm>
#include <cmath>

namespace modeshaper::shape::internal {

std::vector<ActiveBound> ActiveBounds(const Eigen::VectorXd& design, const Eigen::VectorXd& lower,
                                      const Eigen::VectorXd& upper, double tolerance) {
  std::vector<ActiveBound> out;
  auto near = [&](double v, double limit) {
    return std::isfinite(limit) && std::abs(v - limit) <= tolerance * std::max(1.0, std::abs(limit));
  };
  for (Eigen::Index i = 0; i < design.size(); ++i) {
    if (near(design(i), lower(i))) out.push_back({static_cast<int>(i), false, design(i), lower(i)});
    else if (near(design(i), upper(i))) out.push_back({static_cast<int>(i), true, design(i), upper(i)});
  }
  return out;
}

}  // namespace modeshaper::shape::internal
