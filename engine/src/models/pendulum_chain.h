#pragma once
// n-link pendulum (thesis eq. 93-99, generalised to n links). Link i has mass M_i, length l_i, inertia I_i about its centre of mass (at l_i/2),
// angle theta_i from the downward vertical; rotational spring k_1 ties link 1 to ground and
// k_i (i > 1) joins links i-1 and i; optional joint dampers c_i likewise. Linearised about the
// hanging equilibrium:  M theta_dd = D theta - C theta_d + S tau,  tau = -K z.
// Actuation "link" (the thesis' reading): input a is a torque on link a. Actuation "joint":
// input a is a torque at joint a, acting on link a and reacting on link a-1.
// State [theta1_dot .. thetan_dot, theta1 .. thetan] (eq. 98).
#include "models/physical_model.h"

namespace modeshaper::models {

enum class PendulumActuation { kLink, kJoint };

class PendulumChain : public PhysicalModel<PendulumChain> {
 public:
  PendulumChain(int links, std::vector<int> actuated, PendulumActuation mode, bool dampers,
                double gravity);

  std::string type() const override { return "pendulum_chain"; }
  int inputs() const override { return static_cast<int>(actuated_.size()); }
  const std::vector<StateInfo>& state_info() const override { return states_; }
  const std::vector<Parameter>& parameters() const override { return params_; }
  Eigen::VectorXd DefaultParameters() const override;
  double gravity() const { return g_; }
  bool dampers() const { return dampers_; }
  int links() const { return n_; }
  const std::vector<int>& actuated() const { return actuated_; }
  PendulumActuation actuation() const { return mode_; }

  // eq. 95 generalised: M_ii = I_i + M_i (l_i/2)^2 + l_i^2 sum_{k>i} M_k,
  //                     M_ij = l_i (M_j l_j / 2 + l_j sum_{k>j} M_k)  (i < j).
  template <class T>
  MatT<T> MassMatrix(const VecT<T>& x) const {
    const int n = n_;
    VecT<T> beyond(n + 1);  // beyond(i) = sum_{k >= i} M_k
    beyond(n) = T(0.0);
    for (int i = n - 1; i >= 0; --i) beyond(i) = beyond(i + 1) + x(i);
    MatT<T> m(n, n);
    for (int i = 0; i < n; ++i) {
      const T li = x(n + i);
      m(i, i) = x(2 * n + i) + x(i) * (li / 2.0) * (li / 2.0) + li * li * beyond(i + 1);
      for (int j = i + 1; j < n; ++j) {
        const T lj = x(n + j);
        m(i, j) = li * (x(j) * lj / 2.0 + lj * beyond(j + 1));
        m(j, i) = m(i, j);
      }
    }
    return m;
  }

  // eq. 96 generalised: gravity stiffness and the spring chain.
  template <class T>
  MatT<T> StiffnessMatrix(const VecT<T>& x) const {
    const int n = n_;
    VecT<T> beyond(n + 1);
    beyond(n) = T(0.0);
    for (int i = n - 1; i >= 0; --i) beyond(i) = beyond(i + 1) + x(i);
    MatT<T> d = ChainMatrix<T>(x, 3 * n);
    for (int i = 0; i < n; ++i) d(i, i) -= g_ * x(n + i) * (x(i) / 2.0 + beyond(i + 1));
    return d;
  }

  template <class T>
  void Build(const VecT<T>& x, MatT<T>* a, MatT<T>* b) const {
    const int n = n_;
    const MatT<T> m = MassMatrix<T>(x);
    MatT<T> rhs(n, 2 * n + static_cast<Eigen::Index>(actuated_.size()));
    rhs.setZero();
    if (dampers_) rhs.leftCols(n) = ChainMatrix<T>(x, 4 * n);  // -C
    rhs.middleCols(n, n) = StiffnessMatrix<T>(x);
    for (std::size_t c = 0; c < actuated_.size(); ++c) {
      const int j = actuated_[c] - 1;
      rhs(j, 2 * n + static_cast<Eigen::Index>(c)) = T(1.0);
      if (mode_ == PendulumActuation::kJoint && j > 0) rhs(j - 1, 2 * n + static_cast<Eigen::Index>(c)) = T(-1.0);
    }
    const MatT<T> sol = SpdSolve<T>(m, rhs);  // M^-1 [-C, D, S]
    *a = MatT<T>::Zero(2 * n, 2 * n);
    a->topRows(n) = sol.leftCols(2 * n);
    for (int i = 0; i < n; ++i) (*a)(n + i, i) = T(1.0);  // eq. 93
    *b = MatT<T>::Zero(2 * n, static_cast<Eigen::Index>(actuated_.size()));
    b->topRows(n) = sol.rightCols(static_cast<Eigen::Index>(actuated_.size()));
  }

 private:
  // -(chain of springs/dampers starting at parameter offset): diag -(s_i + s_{i+1}), off s_{i+1}.
  template <class T>
  MatT<T> ChainMatrix(const VecT<T>& x, int offset) const {
    const int n = n_;
    MatT<T> d = MatT<T>::Zero(n, n);
    for (int i = 0; i < n; ++i) {
      d(i, i) = -x(offset + i);
      if (i + 1 < n) {
        d(i, i) -= x(offset + i + 1);
        d(i, i + 1) = x(offset + i + 1);
        d(i + 1, i) = x(offset + i + 1);
      }
    }
    return d;
  }

  int n_;
  std::vector<int> actuated_;
  PendulumActuation mode_;
  bool dampers_;
  double g_;
  std::vector<StateInfo> states_;
  std::vector<Parameter> params_;
};

}  // namespace modeshaper::models
