#pragma once
// n-mass spring-damper chain (thesis appendix E, generalised). Spring k_1 and damper c_1 tie
// mass 1 to the wall; k_i, c_i (i > 1) join masses i-1 and i. Forces act on the actuated
// masses. State [x1_dot .. xn_dot, x1 .. xn] as in appendix E.
#include "models/physical_model.h"

namespace modeshaper::models {

class MassChain : public PhysicalModel<MassChain> {
 public:
  MassChain(int masses, std::vector<int> actuated);  // 1-based mass numbers

  std::string type() const override { return "mass_chain"; }
  int inputs() const override { return static_cast<int>(actuated_.size()); }
  const std::vector<StateInfo>& state_info() const override { return states_; }
  const std::vector<Parameter>& parameters() const override { return params_; }
  Eigen::VectorXd DefaultParameters() const override;

  template <class T>
  void Build(const VecT<T>& x, MatT<T>* a, MatT<T>* b) const {
    const int n = n_;
    // x = [m_1..n, k_1..n, c_1..n]
    *a = MatT<T>::Zero(2 * n, 2 * n);
    for (int i = 0; i < n; ++i) {
      const T m = x(i);
      const T k_in = x(n + i), c_in = x(2 * n + i);
      (*a)(i, i) = -c_in / m;
      (*a)(i, n + i) = -k_in / m;
      if (i + 1 < n) {
        const T k_out = x(n + i + 1), c_out = x(2 * n + i + 1);
        (*a)(i, i) += -c_out / m;
        (*a)(i, n + i) += -k_out / m;
        (*a)(i, i + 1) = c_out / m;
        (*a)(i, n + i + 1) = k_out / m;
      }
      if (i > 0) {
        (*a)(i, i - 1) = c_in / m;
        (*a)(i, n + i - 1) = k_in / m;
      }
      (*a)(n + i, i) = T(1.0);
    }
    *b = MatT<T>::Zero(2 * n, static_cast<Eigen::Index>(actuated_.size()));
    for (std::size_t c = 0; c < actuated_.size(); ++c) {
      const int i = actuated_[c] - 1;
      (*b)(i, static_cast<Eigen::Index>(c)) = T(1.0) / x(i);
    }
  }

 private:
  int n_;
  std::vector<int> actuated_;
  std::vector<StateInfo> states_;
  std::vector<Parameter> params_;
};

}  // namespace modeshaper::models
