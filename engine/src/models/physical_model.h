#pragma once
// CRTP base for physical plant models. A model writes its open-loop A(p) and B(p) once,
// templated on the scalar; the base instantiates it with double for values and with
// Eigen::AutoDiffScalar for exact derivatives in the physical parameters. The gains enter as
// A~ = A - B K, whose derivative d A~ / d K(i,j) = -B(:, i) e_j^T is written in closed form.
#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>

#include "modeshaper/models/plant_model.h"

namespace modeshaper::models {

template <class T>
using VecT = Eigen::Matrix<T, Eigen::Dynamic, 1>;
template <class T>
using MatT = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
using AutoDiff = Eigen::AutoDiffScalar<Eigen::VectorXd>;
// The same scalar with its derivative vector stored inline (dynamic size, capacity
// kInlineDerivatives): no heap allocation per scalar operation. Eigen's AutoDiff treats both
// alike (empty derivatives of constants, make_coherent), so the values are the same bit for bit.
constexpr int kInlineDerivatives = 16;
using InlineAutoDiff = Eigen::AutoDiffScalar<Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kInlineDerivatives, 1>>;

// Solves S X = R for a symmetric positive definite S (Cholesky), generic in the scalar so that
// derivatives flow through it.
template <class T>
MatT<T> SpdSolve(const MatT<T>& s, const MatT<T>& rhs) {
  using std::sqrt;
  const Eigen::Index n = s.rows();
  MatT<T> l = MatT<T>::Zero(n, n);
  for (Eigen::Index j = 0; j < n; ++j) {
    T d = s(j, j);
    for (Eigen::Index k = 0; k < j; ++k) d -= l(j, k) * l(j, k);
    l(j, j) = sqrt(d);
    for (Eigen::Index i = j + 1; i < n; ++i) {
      T v = s(i, j);
      for (Eigen::Index k = 0; k < j; ++k) v -= l(i, k) * l(j, k);
      l(i, j) = v / l(j, j);
    }
  }
  MatT<T> x = rhs;
  for (Eigen::Index c = 0; c < x.cols(); ++c) {
    for (Eigen::Index i = 0; i < n; ++i) {
      T v = x(i, c);
      for (Eigen::Index k = 0; k < i; ++k) v -= l(i, k) * x(k, c);
      x(i, c) = v / l(i, i);
    }
    for (Eigen::Index i = n - 1; i >= 0; --i) {
      T v = x(i, c);
      for (Eigen::Index k = i + 1; k < n; ++k) v -= l(k, i) * x(k, c);
      x(i, c) = v / l(i, i);
    }
  }
  return x;
}

template <class Derived>
class PhysicalModel : public PlantModel {
 public:
  Eigen::MatrixXd ClosedLoop(const Eigen::VectorXd& p) const override {
    Eigen::MatrixXd a, b;
    self().Build(VecT<double>(p.head(physical_count())), &a, &b);
    return a - b * Gains(p);
  }

  Eigen::MatrixXd InputMatrix(const Eigen::VectorXd& p) const override {
    Eigen::MatrixXd a, b;
    self().Build(VecT<double>(p.head(physical_count())), &a, &b);
    return b;
  }

  Derivatives Differentiate(const Eigen::VectorXd& p) const override {
    // Up to kInlineDerivatives physical parameters (the three-link pendulum has 12-15) the
    // derivative vectors live inline; larger models use heap-allocated ones.
    if (physical_count() <= kInlineDerivatives) return DifferentiateWith<InlineAutoDiff>(p);
    return DifferentiateWith<AutoDiff>(p);
  }

 private:
  template <class AD>
  Derivatives DifferentiateWith(const Eigen::VectorXd& p) const {
    const int np = physical_count();
    const int n = states();
    VecT<AD> x(np);
    for (int i = 0; i < np; ++i) x(i) = AD(p(i), np, i);
    MatT<AD> a, b;
    self().Build(x, &a, &b);
    // Constants built inside a model carry empty derivative vectors; Eigen's AutoDiff drops
    // derivatives when such a scalar meets a full one in a compound assignment, so give every
    // entry a full-length vector before combining them.
    MakeCoherent(&a, np);
    MakeCoherent(&b, np);
    const Eigen::MatrixXd k = Gains(p);
    std::vector<Eigen::Triplet<double>> trip;
    trip.reserve(static_cast<std::size_t>(n) * static_cast<std::size_t>(n + np));  // dense A~ rows' worth: no regrowth
    Derivatives d;
    d.a.resize(n, n);
    Eigen::MatrixXd bv(b.rows(), b.cols());
    for (Eigen::Index i = 0; i < b.rows(); ++i)
      for (Eigen::Index j = 0; j < b.cols(); ++j) bv(i, j) = b(i, j).value();
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        AD e = a(i, j);
        for (Eigen::Index c = 0; c < b.cols(); ++c) {
          if (k(c, j) != 0.0) e -= b(i, c) * k(c, j);
        }
        d.a(i, j) = e.value();
        const auto& g = e.derivatives();
        for (Eigen::Index q = 0; q < g.size(); ++q)
          if (g(q) != 0.0) trip.emplace_back(i * n + j, static_cast<int>(q), g(q));
      }
    }
    // Gains: K(c, j) sits at parameter np + c*n + j.
    for (Eigen::Index c = 0; c < bv.cols(); ++c)
      for (int i = 0; i < n; ++i)
        if (bv(i, c) != 0.0)
          for (int j = 0; j < n; ++j) trip.emplace_back(i * n + j, np + static_cast<int>(c) * n + j, -bv(i, c));
    d.jacobian.resize(n * n, parameter_count());
    d.jacobian.setFromTriplets(trip.begin(), trip.end());
    return d;
  }

 protected:
  // Appends K1..K(m*n) (row-major) after the physical parameters.
  // Also records the inputs' names and unit for input_info().
  void AddGains(std::vector<Parameter>* params, const std::vector<std::string>& input_names,
                const std::string& input_unit) {
    const int n = states();
    for (const auto& in : input_names) inputs_.push_back({in, input_unit});
    int idx = 1;
    for (const auto& in : input_names) {
      for (int j = 0; j < n; ++j) {
        Parameter g;
        g.name = "K" + std::to_string(idx++);
        g.kind = ParameterKind::kGain;
        g.unit = "";
        g.description = "feedback gain from state " + state_info()[j].name + " to input " + in;
        params->push_back(g);
      }
    }
  }

 public:
  std::vector<InputInfo> input_info() const override { return inputs_; }

 private:
  std::vector<InputInfo> inputs_;
  template <class AD>
  static void MakeCoherent(MatT<AD>* m, int np) {
    for (Eigen::Index i = 0; i < m->rows(); ++i)
      for (Eigen::Index j = 0; j < m->cols(); ++j)
        if ((*m)(i, j).derivatives().size() != np) (*m)(i, j).derivatives().setZero(np);
  }
  const Derived& self() const { return static_cast<const Derived&>(*this); }
  Eigen::MatrixXd Gains(const Eigen::VectorXd& p) const {
    const int n = states();
    const int m = inputs();
    const int np = physical_count();
    Eigen::MatrixXd k(m, n);
    for (int c = 0; c < m; ++c)
      for (int j = 0; j < n; ++j) k(c, j) = p(np + c * n + j);
    return k;
  }
};

}  // namespace modeshaper::models
