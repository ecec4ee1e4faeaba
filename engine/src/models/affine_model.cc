#include "models/affine_model.h"

#include <cmath>
#include <map>

#include "modeshaper/error.h"

namespace modeshaper::models {
namespace {
std::string EntryName(int r, int c) { return "a_" + std::to_string(r + 1) + "_" + std::to_string(c + 1); }
}  // namespace

AffineModel::AffineModel(Eigen::MatrixXd a0, std::vector<std::pair<int, int>> free,
                         std::vector<EntryEquality> equalities, Eigen::MatrixXd input_matrix,
                         const std::string& path)
    : a0_(std::move(a0)), free_(std::move(free)), b_(std::move(input_matrix)) {
  const int n = static_cast<int>(a0_.rows());
  for (int i = 0; i < n; ++i) states_.push_back({"z" + std::to_string(i + 1), "", false});
  std::map<std::pair<int, int>, int> index;
  for (std::size_t k = 0; k < free_.size(); ++k) {
    auto [r, c] = free_[k];
    const std::string here = path + "/free/" + std::to_string(k);
    if (r < 0 || r >= n || c < 0 || c >= n) {
      throw JobError(ErrorCode::kInvalidSpec, here, here + ": entry (" + std::to_string(r + 1) + ", " +
                                                        std::to_string(c + 1) + ") is outside the " +
                                                        std::to_string(n) + " x " + std::to_string(n) + " matrix");
    }
    if (!index.emplace(free_[k], static_cast<int>(k)).second) {
      throw JobError(ErrorCode::kInvalidSpec, here, here + ": entry " + EntryName(r, c) + " is listed twice");
    }
    params_.push_back({EntryName(r, c), "", ParameterKind::kPhysical, "free entry of A~"});
  }
  for (std::size_t e = 0; e < equalities.size(); ++e) {
    LinearEquality eq;
    eq.rhs = equalities[e].rhs;
    eq.label = path + "/equalities/" + std::to_string(e);
    for (std::size_t t = 0; t < equalities[e].terms.size(); ++t) {
      const auto& term = equalities[e].terms[t];
      const std::string here = eq.label + "/terms/" + std::to_string(t);
      if (term.row < 0 || term.row >= n || term.col < 0 || term.col >= n) {
        throw JobError(ErrorCode::kInvalidSpec, here, here + ": names entry (" + std::to_string(term.row + 1) + ", " +
                                                          std::to_string(term.col + 1) + "), which does not exist");
      }
      auto it = index.find({term.row, term.col});
      if (it == index.end()) eq.rhs -= term.coefficient * a0_(term.row, term.col);
      else eq.terms.emplace_back(it->second, term.coefficient);
    }
    if (eq.terms.empty()) {
      if (std::abs(eq.rhs) > 1e-12 * std::max(1.0, a0_.cwiseAbs().maxCoeff())) {
        throw JobError(ErrorCode::kInconsistentConstraints, eq.label,
                       eq.label + ": involves only fixed entries and does not hold (residual " +
                           std::to_string(eq.rhs) + ")");
      }
      continue;
    }
    equalities_.push_back(std::move(eq));
  }
  if (b_.size() == 0) b_ = Eigen::MatrixXd::Zero(n, 0);
}

Eigen::VectorXd AffineModel::DefaultParameters() const {
  Eigen::VectorXd p(static_cast<Eigen::Index>(free_.size()));
  for (std::size_t k = 0; k < free_.size(); ++k) p(static_cast<Eigen::Index>(k)) = a0_(free_[k].first, free_[k].second);
  return p;
}

Eigen::MatrixXd AffineModel::ClosedLoop(const Eigen::VectorXd& p) const {
  Eigen::MatrixXd a = a0_;
  for (std::size_t k = 0; k < free_.size(); ++k) a(free_[k].first, free_[k].second) = p(static_cast<Eigen::Index>(k));
  return a;
}

Derivatives AffineModel::Differentiate(const Eigen::VectorXd& p) const {
  Derivatives d;
  d.a = ClosedLoop(p);
  const int n = states();
  std::vector<Eigen::Triplet<double>> trip;
  for (std::size_t k = 0; k < free_.size(); ++k)
    trip.emplace_back(free_[k].first * n + free_[k].second, static_cast<int>(k), 1.0);
  d.jacobian.resize(n * n, static_cast<Eigen::Index>(free_.size()));
  d.jacobian.setFromTriplets(trip.begin(), trip.end());
  return d;
}

}  // namespace modeshaper::models
