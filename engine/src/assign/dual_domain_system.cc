#include "assign/dual_domain_system.h"

namespace modeshaper::assign {

DualDomainSystem::DualDomainSystem(const AffineStructure& s, bool gamma_free)
    : s_(s), n_(s.n) {
  direct_.assign(static_cast<std::size_t>(size()), 0);
  free_slot_.assign(static_cast<std::size_t>(n_ * n_), -1);
  for (std::size_t k = 0; k < s.free.size(); ++k) free_slot_[static_cast<std::size_t>(s.free[k])] = static_cast<int>(k);
  // eq. 75: every eigenvalue is directly defined.
  for (int k = 0; k < n_ / 2; ++k) direct_[static_cast<std::size_t>(LambdaRe(k))] = direct_[static_cast<std::size_t>(LambdaIm(k))] = 1;
  // gamma has one entry per column of [X, conj(X)]; the conjugate's equals its partner's.
  for (int c = 0; c < n_; ++c) direct_[static_cast<std::size_t>(Gamma(c))] = (c >= n_ / 2 || !gamma_free) ? 1 : 0;
  column_rows_.assign(static_cast<std::size_t>(n_), {});
  for (int i = 0; i < n_; ++i) {
    for (int j = 0; j < n_; ++j) {
      const bool is_free = free_slot_[static_cast<std::size_t>(i * n_ + j)] >= 0;
      if (!is_free) direct_[static_cast<std::size_t>(Entry(i, j))] = 1;
      if (is_free || s.values(i, j) != 0.0) column_rows_[static_cast<std::size_t>(j)].push_back(i);
    }
  }
  Renumber();
}

int DualDomainSystem::direct_count() const {
  int c = 0;
  for (char d : direct_) c += d;
  return c;
}

void DualDomainSystem::SetDirect(int index, bool on) {
  direct_[static_cast<std::size_t>(index)] = on ? 1 : 0;
  Renumber();
}

void DualDomainSystem::Renumber() {
  column_.assign(direct_.size(), -1);
  unknowns_.clear();
  for (int i = 0; i < size(); ++i) {
    if (direct_[static_cast<std::size_t>(i)]) continue;
    column_[static_cast<std::size_t>(i)] = static_cast<int>(unknowns_.size());
    unknowns_.push_back(i);
  }
}

Eigen::MatrixXd DualDomainSystem::A(const Eigen::VectorXd& y) const {
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      y.data() + Entry(0, 0), n_, n_);
}

Eigen::VectorXd DualDomainSystem::Residual(const Eigen::VectorXd& y) const {
  const int n = n_, h = n_ / 2;
  Eigen::VectorXd r(equations());
  const Eigen::MatrixXd a = A(y);
  for (int k = 0; k < h; ++k) {
    const auto xr = y.segment(XRe(k, 0), n), xi = y.segment(XIm(k, 0), n);
    const double lr = y(LambdaRe(k)), li = y(LambdaIm(k));
    r.segment(k * 2 * n, n) = a * xr - lr * xr + li * xi;       // eq. 71, real part
    r.segment(k * 2 * n + n, n) = a * xi - lr * xi - li * xr;   // eq. 71, imaginary part
    r(n * n + k) = xr.squaredNorm() + xi.squaredNorm() - y(Gamma(k)) * y(Gamma(k));  // eq. 79
  }
  if (s_.equality.rows() > 0) {
    Eigen::VectorXd af(static_cast<Eigen::Index>(s_.free.size()));
    for (std::size_t f = 0; f < s_.free.size(); ++f) af(static_cast<Eigen::Index>(f)) = y(Entry(0, 0) + s_.free[f]);
    r.tail(s_.equality.rows()) = s_.equality * af - s_.rhs;    // eq. 72
  }
  return r;
}

SparseMatrix DualDomainSystem::Jacobian(const Eigen::VectorXd& y) const {
  const int n = n_, h = n_ / 2;
  const Eigen::MatrixXd a = A(y);
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(static_cast<std::size_t>(h) * (4 * static_cast<std::size_t>(n) + 2 * s_.free.size() + 8 * static_cast<std::size_t>(n)));
  for (int k = 0; k < h; ++k) {
    const int re = k * 2 * n, im = re + n;
    const double lr = y(LambdaRe(k)), li = y(LambdaIm(k));
    for (int j = 0; j < n; ++j) {
      if (int c = column(XRe(k, j)); c >= 0) {
        for (int i : column_rows_[static_cast<std::size_t>(j)]) t.emplace_back(re + i, c, a(i, j));
        t.emplace_back(re + j, c, -lr);
        t.emplace_back(im + j, c, -li);
        t.emplace_back(n * n + k, c, 2 * y(XRe(k, j)));
      }
      if (int c = column(XIm(k, j)); c >= 0) {
        for (int i : column_rows_[static_cast<std::size_t>(j)]) t.emplace_back(im + i, c, a(i, j));
        t.emplace_back(im + j, c, -lr);
        t.emplace_back(re + j, c, li);
        t.emplace_back(n * n + k, c, 2 * y(XIm(k, j)));
      }
    }
    if (int c = column(Gamma(k)); c >= 0) t.emplace_back(n * n + k, c, -2 * y(Gamma(k)));
  }
  const int eq0 = n * n + h;
  for (std::size_t f = 0; f < s_.free.size(); ++f) {
    const int e = s_.free[f], i = e / n, j = e % n;
    const int c = column(Entry(i, j));
    if (c < 0) continue;
    for (int k = 0; k < h; ++k) {
      t.emplace_back(k * 2 * n + i, c, y(XRe(k, j)));
      t.emplace_back(k * 2 * n + n + i, c, y(XIm(k, j)));
    }
    for (Eigen::Index q = 0; q < s_.equality.rows(); ++q)
      if (s_.equality(q, static_cast<Eigen::Index>(f)) != 0.0) t.emplace_back(eq0 + static_cast<int>(q), c, s_.equality(q, static_cast<Eigen::Index>(f)));
  }
  SparseMatrix j(equations(), columns());
  j.setFromTriplets(t.begin(), t.end());
  return j;
}

void DualDomainSystem::Step(Eigen::VectorXd* y, const Eigen::VectorXd& delta, double alpha) const {
  for (std::size_t c = 0; c < unknowns_.size(); ++c) (*y)(unknowns_[c]) += alpha * delta(static_cast<Eigen::Index>(c));
}

}  // namespace modeshaper::assign
