#pragma once
// Smoothed differentiation of sampled kinematics (Savitzky-Golay): the inertial terms of the
// dynamic inverse dynamics (section II.4.b) come from local polynomial fits, since twice
// differencing marker noise would swamp them.
#include <Eigen/Dense>

namespace modeshaper::caterpillar {

// Second derivative of each column of `series` (frames x k), sampled every `dt` seconds, from a
// least-squares polynomial of degree `order` over `window` samples centred on each frame (shifted
// inwards at the ends). Requires 2 <= order < window <= frames.
Eigen::MatrixXd SmoothedSecondDerivative(const Eigen::MatrixXd& series, double dt, int window, int order);

}  // namespace modeshaper::caterpillar
