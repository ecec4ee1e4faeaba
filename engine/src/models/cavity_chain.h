#pragma once
// n-cavity hydraulic chain (thesis appendix D, generalised from 6 cavities). Cavity i holds
// volume V_i at pressure P_i = kappa_i V_i; tube i joins cavity i to i+1 (the last tube vents
// cavity n to ambient) with conductance
//   alpha_i = pi R_i^4 / (128 eta L_i) + pi R_i^3 / (128 eta 55.54)     (eq. 109)
// and a feedback-controlled gear pump feeds each cavity of the pumped set: u = -K V.
#include "models/physical_model.h"

namespace modeshaper::models {

class CavityChain : public PhysicalModel<CavityChain> {
 public:
  CavityChain(int cavities, std::vector<int> pumped);  // pumped: 1-based cavity numbers

  std::string type() const override { return "cavity_chain"; }
  int inputs() const override { return static_cast<int>(pumped_.size()); }
  const std::vector<StateInfo>& state_info() const override { return states_; }
  const std::vector<Parameter>& parameters() const override { return params_; }
  Eigen::VectorXd DefaultParameters() const override;

  template <class T>
  void Build(const VecT<T>& x, MatT<T>* a, MatT<T>* b) const {
    const int n = n_;
    // x = [kappa_1..n, R_1..n, L_1..n, eta]
    const T eta = x(3 * n);
    const double pi = 3.14159265358979323846;
    VecT<T> alpha(n);
    for (int i = 0; i < n; ++i) {
      const T r = x(n + i), len = x(2 * n + i);
      alpha(i) = pi * r * r * r * r / (128.0 * eta * len) + pi * r * r * r / (128.0 * eta * 55.54);
    }
    *a = MatT<T>::Zero(n, n);
    for (int i = 0; i < n; ++i) {
      const T kappa = x(i);
      T out = alpha(i);                  // tube i: to cavity i+1, or to ambient for the last
      if (i > 0) out += alpha(i - 1);    // tube i-1: from cavity i-1
      (*a)(i, i) = -kappa * out;
      if (i + 1 < n) {
        (*a)(i, i + 1) = alpha(i) * x(i + 1);
        (*a)(i + 1, i) = alpha(i) * kappa;
      }
    }
    *b = MatT<T>::Zero(n, static_cast<Eigen::Index>(pumped_.size()));
    for (std::size_t c = 0; c < pumped_.size(); ++c) (*b)(pumped_[c] - 1, static_cast<Eigen::Index>(c)) = T(1.0);
  }

 private:
  int n_;
  std::vector<int> pumped_;
  std::vector<StateInfo> states_;
  std::vector<Parameter> params_;
};

}  // namespace modeshaper::models
