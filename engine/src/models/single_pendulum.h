#pragma once
// Single pendulum with joint spring and damper (thesis eq. 124-125): mass m at distance l from
// the pivot, inertia I about the pivot, joint torque T = -K z,
//   A~ = [ -c/I - K1/I   (-m g l - k)/I - K2/I ]
//        [      1                  0           ],   z = [theta_dot, theta].
#include "models/physical_model.h"

namespace modeshaper::models {

class SinglePendulum : public PhysicalModel<SinglePendulum> {
 public:
  SinglePendulum(bool actuated, double gravity);

  std::string type() const override { return "single_pendulum"; }
  int inputs() const override { return actuated_ ? 1 : 0; }
  const std::vector<StateInfo>& state_info() const override { return states_; }
  const std::vector<Parameter>& parameters() const override { return params_; }
  Eigen::VectorXd DefaultParameters() const override;

  template <class T>
  void Build(const VecT<T>& x, MatT<T>* a, MatT<T>* b) const {
    // x = [m, l, I, k, c]
    const T inertia = x(2);
    *a = MatT<T>::Zero(2, 2);
    (*a)(0, 0) = -x(4) / inertia;
    (*a)(0, 1) = (-x(0) * g_ * x(1) - x(3)) / inertia;
    (*a)(1, 0) = T(1.0);
    *b = MatT<T>::Zero(2, actuated_ ? 1 : 0);
    if (actuated_) (*b)(0, 0) = T(1.0) / inertia;
  }

 private:
  bool actuated_;
  double g_;
  std::vector<StateInfo> states_;
  std::vector<Parameter> params_;
};

}  // namespace modeshaper::models
