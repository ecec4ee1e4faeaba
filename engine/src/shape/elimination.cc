#include "shape/elimination.h"

#include <cmath>

namespace modeshaper::shape::internal {

Elimination EliminateInOrder(const Eigen::MatrixXd& rows, const Eigen::VectorXd& rhs, double tolerance) {
  const Eigen::Index m = rows.rows(), n = rows.cols();
  const bool check = rhs.size() == m;
  Elimination out;
  out.redundant.assign(static_cast<std::size_t>(m), false);
  Eigen::MatrixXd basis(std::min(m, n), n);   // reduced rows, pivot column scaled to 1
  Eigen::VectorXd basis_rhs(std::min(m, n));
  std::vector<Eigen::Index> pivot;
  for (Eigen::Index i = 0; i < m; ++i) {
    Eigen::RowVectorXd v = rows.row(i);
    double b = check ? rhs(i) : 0.0;
    const double scale = v.cwiseAbs().maxCoeff();
    if (scale > 0) {
      v /= scale;
      b /= scale;
    }
    const double b0 = b;
    for (std::size_t k = 0; k < pivot.size(); ++k) {
      const double f = v(pivot[k]);
      if (f == 0.0) continue;
      v -= f * basis.row(static_cast<Eigen::Index>(k));
      b -= f * basis_rhs(static_cast<Eigen::Index>(k));
    }
    Eigen::Index p = 0;
    const double size = n > 0 ? v.cwiseAbs().maxCoeff(&p) : 0.0;
    if (size <= tolerance) {
      out.redundant[static_cast<std::size_t>(i)] = true;
      if (check && out.inconsistent < 0 && std::abs(b) > tolerance * std::max(1.0, std::abs(b0))) {
        out.inconsistent = static_cast<int>(i);
        out.inconsistent_residual = scale > 0 ? b * scale : b;
      }
      continue;
    }
    const auto k = static_cast<Eigen::Index>(pivot.size());
    basis.row(k) = v / v(p);
    basis_rhs(k) = b / v(p);
    pivot.push_back(p);
    out.independent.push_back(static_cast<int>(i));
  }
  out.reduced = basis.topRows(static_cast<Eigen::Index>(pivot.size()));
  for (Eigen::Index k = 0; k < out.reduced.rows(); ++k) {
    const double s = out.reduced.row(k).cwiseAbs().maxCoeff();
    out.reduced.row(k) /= s;
  }
  return out;
}

}  // namespace modeshaper::shape::internal
