#include "caterpillar/lsi.h"

#include <cmath>
#include <limits>

namespace modeshaper::caterpillar {
namespace {

// Least squares on the passive columns only; the others stay zero.
Eigen::VectorXd SolveOnSet(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, const std::vector<bool>& passive) {
  std::vector<Eigen::Index> cols;
  for (Eigen::Index j = 0; j < a.cols(); ++j) {
    if (passive[static_cast<std::size_t>(j)]) cols.push_back(j);
  }
  Eigen::VectorXd s = Eigen::VectorXd::Zero(a.cols());
  if (cols.empty()) return s;
  Eigen::MatrixXd sub(a.rows(), static_cast<Eigen::Index>(cols.size()));
  for (std::size_t k = 0; k < cols.size(); ++k) sub.col(static_cast<Eigen::Index>(k)) = a.col(cols[k]);
  const Eigen::VectorXd y = sub.colPivHouseholderQr().solve(b);
  for (std::size_t k = 0; k < cols.size(); ++k) s(cols[k]) = y(static_cast<Eigen::Index>(k));
  return s;
}

}  // namespace

LsiResult NonNegativeLeastSquares(const Eigen::MatrixXd& a, const Eigen::VectorXd& b) {
  const Eigen::Index n = a.cols();
  LsiResult out;
  out.x = Eigen::VectorXd::Zero(n);
  std::vector<bool> passive(static_cast<std::size_t>(n), false);
  const double tol = 10 * std::numeric_limits<double>::epsilon() * std::max<double>(1.0, a.norm()) *
                     static_cast<double>(std::max(a.rows(), n)) * std::max(1.0, b.norm());
  const int max_iter = 3 * static_cast<int>(n) + 30;
  Eigen::VectorXd w = a.transpose() * (b - a * out.x);
  while (true) {
    Eigen::Index t = -1;
    double best = tol;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (!passive[static_cast<std::size_t>(j)] && w(j) > best) {
        best = w(j);
        t = j;
      }
    }
    if (t < 0) break;
    if (++out.iterations > max_iter) {
      out.status = SolveStatus::kIterationLimit;
      return out;
    }
    passive[static_cast<std::size_t>(t)] = true;
    Eigen::VectorXd s = SolveOnSet(a, b, passive);
    // Step back towards the feasible region until every passive component is positive.
    for (int guard = 0; guard <= n; ++guard) {
      double alpha = 2;
      for (Eigen::Index j = 0; j < n; ++j) {
        if (passive[static_cast<std::size_t>(j)] && s(j) <= 0) {
          alpha = std::min(alpha, out.x(j) / (out.x(j) - s(j)));
        }
      }
      if (alpha > 1) break;
      out.x += alpha * (s - out.x);
      for (Eigen::Index j = 0; j < n; ++j) {
        if (passive[static_cast<std::size_t>(j)] && out.x(j) <= tol) {
          passive[static_cast<std::size_t>(j)] = false;
          out.x(j) = 0;
        }
      }
      s = SolveOnSet(a, b, passive);
    }
    out.x = s;
    w = a.transpose() * (b - a * out.x);
  }
  for (Eigen::Index j = 0; j < n; ++j) out.active += out.x(j) > 0 ? 1 : 0;
  out.status = SolveStatus::kConverged;
  return out;
}

LsiResult InequalityLeastSquares(const Eigen::MatrixXd& e, const Eigen::VectorXd& f,
                                 const Eigen::MatrixXd& g, const Eigen::VectorXd& h) {
  const Eigen::Index n = e.cols();
  LsiResult out;
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(e);
  const Eigen::MatrixXd r = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>();
  const double rmax = r.diagonal().cwiseAbs().maxCoeff();
  if (e.rows() < n || !(r.diagonal().cwiseAbs().minCoeff() > 1e-13 * rmax)) {
    out.status = SolveStatus::kSingular;
    return out;
  }
  const Eigen::VectorXd f1 = (qr.householderQ().transpose() * f).head(n);
  const auto tri = r.triangularView<Eigen::Upper>();
  const Eigen::VectorXd x0 = tri.solve(f1);  // unconstrained solution
  if (g.rows() == 0 || ((g * x0 - h).array() >= 0).all()) {
    out.x = x0;
    out.status = SolveStatus::kConverged;
    return out;
  }
  // LDP in z = R x - f1: min ||z|| s.t. (G R^-1) z >= h - G x0.
  const Eigen::MatrixXd gt = tri.transpose().solve(g.transpose()).transpose();  // G R^-1
  const Eigen::VectorXd ht = h - g * x0;
  Eigen::MatrixXd a(n + 1, g.rows());
  a.topRows(n) = gt.transpose();
  a.row(n) = ht.transpose();
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n + 1);
  b(n) = 1;
  LsiResult nn = NonNegativeLeastSquares(a, b);
  out.iterations = nn.iterations;
  out.active = nn.active;
  if (nn.status != SolveStatus::kConverged) {
    out.status = nn.status;
    return out;
  }
  const Eigen::VectorXd res = a * nn.x - b;
  if (!(std::abs(res(n)) > 1e-12)) {
    out.status = SolveStatus::kInfeasible;
    return out;
  }
  const Eigen::VectorXd z = -res.head(n) / res(n);
  out.x = x0 + tri.solve(z);
  out.status = SolveStatus::kConverged;
  return out;
}

}  // namespace modeshaper::caterpillar
