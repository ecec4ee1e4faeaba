// Elimination of the model's linear equalities g(A~) = 0 from the design variables.
#include <cmath>

#include "modeshaper/error.h"
#include "optimize/formulation.h"

namespace modeshaper::optimize::internal {

DesignMap::DesignMap(const OptimizeProblem& p, const std::string& path) {
  const int nd = static_cast<int>(p.design.size());
  std::vector<int> column(static_cast<std::size_t>(p.model->parameter_count()), -1);
  for (int k = 0; k < nd; ++k) column[static_cast<std::size_t>(p.design[static_cast<std::size_t>(k)])] = k;
  const auto eqs = p.model->equalities();
  // [E | r] over the design variables; fixed parameters fold into r.
  Eigen::MatrixXd e = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(eqs.size()), nd + 1);
  for (std::size_t q = 0; q < eqs.size(); ++q) {
    double rhs = eqs[q].rhs;
    for (const auto& [idx, coef] : eqs[q].terms) {
      const int c = column[static_cast<std::size_t>(idx)];
      if (c < 0) rhs -= coef * p.nominal(idx);
      else e(static_cast<Eigen::Index>(q), c) += coef;
    }
    e(static_cast<Eigen::Index>(q), nd) = rhs;
  }
  // Reduced row echelon form with partial pivoting.
  const double tol = 1e-12 * std::max(1.0, e.size() > 0 ? e.cwiseAbs().maxCoeff() : 0.0);
  Eigen::Index row = 0;
  std::vector<int> pivots;
  for (int c = 0; c < nd && row < e.rows(); ++c) {
    Eigen::Index best = row;
    e.col(c).segment(row, e.rows() - row).cwiseAbs().maxCoeff(&best);
    best += row;
    if (std::abs(e(best, c)) <= tol) continue;
    e.row(row).swap(e.row(best));
    e.row(row) /= e(row, c);
    for (Eigen::Index r = 0; r < e.rows(); ++r)
      if (r != row) e.row(r) -= e(r, c) * e.row(row);
    pivots.push_back(c);
    ++row;
  }
  for (Eigen::Index r = row; r < e.rows(); ++r) {
    if (std::abs(e(r, nd)) > 1e-9 * std::max(1.0, e.col(nd).cwiseAbs().maxCoeff())) {
      throw JobError(ErrorCode::kInconsistentConstraints, path + "/model/equalities",
                     "the linear equalities contradict each other once the fixed parameters are inserted");
    }
  }
  std::vector<char> is_pivot(static_cast<std::size_t>(nd), 0);
  for (int c : pivots) is_pivot[static_cast<std::size_t>(c)] = 1;
  for (int c = 0; c < nd; ++c) (is_pivot[static_cast<std::size_t>(c)] ? dependent_ : independent_).push_back(c);
  d0_ = Eigen::VectorXd::Zero(nd);
  t_ = Eigen::MatrixXd::Zero(nd, static_cast<Eigen::Index>(independent_.size()));
  for (std::size_t j = 0; j < independent_.size(); ++j) t_(independent_[j], static_cast<Eigen::Index>(j)) = 1.0;
  for (std::size_t r = 0; r < pivots.size(); ++r) {
    const auto rr = static_cast<Eigen::Index>(r);
    d0_(pivots[r]) = e(rr, nd);
    for (std::size_t j = 0; j < independent_.size(); ++j) t_(pivots[r], static_cast<Eigen::Index>(j)) = -e(rr, independent_[j]);
  }
}

Eigen::VectorXd DesignMap::Reduce(const Eigen::VectorXd& design) const {
  Eigen::VectorXd y(reduced());
  for (int j = 0; j < reduced(); ++j) y(j) = design(independent_[static_cast<std::size_t>(j)]);
  return y;
}

}  // namespace modeshaper::optimize::internal
