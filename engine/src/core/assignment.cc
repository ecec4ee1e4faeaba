#include "modeshaper/assignment.h"

#include <limits>
#include <stdexcept>

namespace modeshaper {

void MinCostAssignmentInto(const Eigen::MatrixXd& cost, AssignmentScratch* sc, std::vector<int>* row_to_col) {
  const int n = static_cast<int>(cost.rows());
  const int m = static_cast<int>(cost.cols());
  if (n > m) throw std::invalid_argument("MinCostAssignment: more rows than columns");
  const double inf = std::numeric_limits<double>::infinity();
  const auto at = [](int k) { return static_cast<std::size_t>(k); };
  // 1-based potentials formulation; p[j] = row matched to column j.
  std::vector<double>& u = sc->u;
  std::vector<double>& v = sc->v;
  std::vector<double>& minv = sc->minv;
  std::vector<int>& p = sc->p;
  std::vector<int>& way = sc->way;
  std::vector<char>& used = sc->used;
  u.assign(at(n + 1), 0.0);
  v.assign(at(m + 1), 0.0);
  p.assign(at(m + 1), 0);
  way.assign(at(m + 1), 0);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    minv.assign(at(m + 1), inf);
    used.assign(at(m + 1), 0);
    do {
      used[at(j0)] = 1;
      const int i0 = p[at(j0)];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[at(j)]) continue;
        const double cur = cost(i0 - 1, j - 1) - u[at(i0)] - v[at(j)];
        if (cur < minv[at(j)]) {
          minv[at(j)] = cur;
          way[at(j)] = j0;
        }
        if (minv[at(j)] < delta) {
          delta = minv[at(j)];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[at(j)]) {
          u[at(p[at(j)])] += delta;
          v[at(j)] -= delta;
        } else {
          minv[at(j)] -= delta;
        }
      }
      j0 = j1;
    } while (p[at(j0)] != 0);
    do {
      const int j1 = way[at(j0)];
      p[at(j0)] = p[at(j1)];
      j0 = j1;
    } while (j0 != 0);
  }
  row_to_col->assign(at(n), -1);
  for (int j = 1; j <= m; ++j)
    if (p[at(j)] != 0) (*row_to_col)[at(p[at(j)] - 1)] = j - 1;
}

std::vector<int> MinCostAssignment(const Eigen::MatrixXd& cost) {
  AssignmentScratch sc;
  std::vector<int> row_to_col;
  MinCostAssignmentInto(cost, &sc, &row_to_col);
  return row_to_col;
}

void MatchEigenvaluesInto(const Eigen::VectorXcd& targets, const Eigen::VectorXcd& computed, AssignmentScratch* sc,
                          std::vector<int>* row_to_col) {
  sc->cost.resize(targets.size(), computed.size());
  for (Eigen::Index i = 0; i < targets.size(); ++i)
    for (Eigen::Index j = 0; j < computed.size(); ++j) sc->cost(i, j) = std::abs(targets(i) - computed(j));
  MinCostAssignmentInto(sc->cost, sc, row_to_col);
}

std::vector<int> MatchEigenvalues(const Eigen::VectorXcd& targets, const Eigen::VectorXcd& computed) {
  AssignmentScratch sc;
  std::vector<int> row_to_col;
  MatchEigenvaluesInto(targets, computed, &sc, &row_to_col);
  return row_to_col;
}

}  // namespace modeshaper
