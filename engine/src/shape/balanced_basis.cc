#include "shape/balanced_basis.h"

#include <algorithm>
#include <deque>

#include "modeshaper/error.h"

namespace modeshaper::shape::internal {

BalancedBasis::BalancedBasis(Eigen::MatrixXd matrix, std::vector<int> block, int blocks, double tolerance)
    : g_(std::move(matrix)), block_(std::move(block)), blocks_(blocks), tol_(tolerance),
      pivot_row_(static_cast<std::size_t>(g_.cols()), -1), row_owner_(static_cast<std::size_t>(g_.rows()), -1) {}

std::vector<int> BalancedBasis::Load() const {
  std::vector<int> load(static_cast<std::size_t>(blocks_), 0);
  for (int c : chosen_) ++load[static_cast<std::size_t>(block_[static_cast<std::size_t>(c)])];
  return load;
}

bool BalancedBasis::Grow(const std::vector<int>& capacity) {
  while (static_cast<int>(chosen_.size()) < rank()) {
    const std::vector<int> path = ShortestPath(capacity);
    if (path.empty()) return false;
    Augment(path);
    ++augmentations_;
  }
  return true;
}

// Exchange graph D(I) (Schrijver thm. 41.2): arcs z -> y when I - y + z respects the capacities
// (y, z in the same block), arcs y -> z when I - y + z is independent in the column matroid
// (G(pivot_row(y), z) != 0). Sources: z with I + z independent; sinks: z whose block has room.
std::vector<int> BalancedBasis::ShortestPath(const std::vector<int>& capacity) const {
  const int n = static_cast<int>(g_.cols());
  const std::vector<int> load = Load();
  std::vector<std::vector<int>> members(static_cast<std::size_t>(blocks_));
  for (int c : chosen_) members[static_cast<std::size_t>(block_[static_cast<std::size_t>(c)])].push_back(c);
  std::vector<int> parent(static_cast<std::size_t>(n), -2);  // -2: unseen, -1: source
  std::deque<int> queue;
  std::vector<Eigen::Index> free_rows;
  for (Eigen::Index k = 0; k < g_.rows(); ++k)
    if (row_owner_[static_cast<std::size_t>(k)] < 0) free_rows.push_back(k);
  for (int z = 0; z < n; ++z) {
    if (pivot_row_[static_cast<std::size_t>(z)] >= 0) continue;
    for (Eigen::Index k : free_rows) {
      if (std::abs(g_(k, z)) > tol_) {
        parent[static_cast<std::size_t>(z)] = -1;
        queue.push_back(z);
        break;
      }
    }
  }
  while (!queue.empty()) {
    const int u = queue.front();
    queue.pop_front();
    const auto us = static_cast<std::size_t>(u);
    if (pivot_row_[us] < 0) {
      const auto b = static_cast<std::size_t>(block_[us]);
      if (load[b] < capacity[b]) {
        std::vector<int> path;
        for (int v = u; v >= 0; v = parent[static_cast<std::size_t>(v)]) path.push_back(v);
        std::reverse(path.begin(), path.end());
        return path;
      }
      for (int y : members[b]) {
        if (parent[static_cast<std::size_t>(y)] != -2) continue;
        parent[static_cast<std::size_t>(y)] = u;
        queue.push_back(y);
      }
    } else {
      const Eigen::Index row = pivot_row_[us];
      for (int z = 0; z < n; ++z) {
        const auto zs = static_cast<std::size_t>(z);
        if (parent[zs] != -2 || pivot_row_[zs] >= 0 || std::abs(g_(row, z)) <= tol_) continue;
        parent[zs] = u;
        queue.push_back(z);
      }
    }
  }
  return {};
}

void BalancedBasis::Augment(const std::vector<int>& path) {
  // path = z0, y1, z1, ..., yk, zk: the y (odd positions) leave, the z join.
  for (std::size_t i = 1; i < path.size(); i += 2) {
    const auto y = static_cast<std::size_t>(path[i]);
    row_owner_[static_cast<std::size_t>(pivot_row_[y])] = -1;
    pivot_row_[y] = -1;
    chosen_.erase(std::find(chosen_.begin(), chosen_.end(), path[i]));
  }
  for (std::size_t i = 0; i < path.size(); i += 2) Pivot(path[i]);
}

void BalancedBasis::Pivot(int column) {
  Eigen::Index best = -1;
  double best_abs = tol_;
  for (Eigen::Index k = 0; k < g_.rows(); ++k) {
    if (row_owner_[static_cast<std::size_t>(k)] >= 0) continue;
    if (std::abs(g_(k, column)) > best_abs) {
      best_abs = std::abs(g_(k, column));
      best = k;
    }
  }
  if (best < 0) {
    throw JobError(ErrorCode::kInternal, "",
                   "shapeability: an augmenting path lost independence numerically (column " +
                       std::to_string(column) + ", pivot tolerance " + std::to_string(tol_) + ")");
  }
  g_.row(best) /= g_(best, column);
  const double chop = tol_ * 1e-3;
  for (Eigen::Index k = 0; k < g_.rows(); ++k) {
    if (k == best) continue;
    const double f = g_(k, column);
    if (f == 0.0) continue;
    g_.row(k) -= f * g_.row(best);
    g_.row(k) = (g_.row(k).array().abs() < chop).select(0.0, g_.row(k));
    g_(k, column) = 0.0;
  }
  row_owner_[static_cast<std::size_t>(best)] = column;
  pivot_row_[static_cast<std::size_t>(column)] = static_cast<int>(best);
  chosen_.push_back(column);
}

}  // namespace modeshaper::shape::internal
