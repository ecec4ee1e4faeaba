#include "caterpillar/differentiate.h"

#include <algorithm>

namespace modeshaper::caterpillar {

Eigen::MatrixXd SmoothedSecondDerivative(const Eigen::MatrixXd& series, double dt, int window, int order) {
  const auto frames = static_cast<int>(series.rows());
  Eigen::MatrixXd out(series.rows(), series.cols());
  const int half = window / 2;
  for (int i = 0; i < frames; ++i) {
    const int lo = std::clamp(i - half, 0, frames - window);
    Eigen::MatrixXd v(window, order + 1);
    for (int r = 0; r < window; ++r) {
      const double tau = lo + r - i;  // in samples, centred on frame i
      double p = 1;
      for (int c = 0; c <= order; ++c, p *= tau) v(r, c) = p;
    }
    // Row 2 of pinv(V) gives the quadratic coefficient c_2; y'' = 2 c_2 / dt^2.
    const Eigen::MatrixXd pinv = v.colPivHouseholderQr().solve(Eigen::MatrixXd::Identity(window, window));
    const Eigen::RowVectorXd filter = pinv.row(2) * (2.0 / (dt * dt));
    out.row(i) = filter * series.middleRows(lo, window);
  }
  return out;
}

}  // namespace modeshaper::caterpillar
