#include "shape/structure.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "modeshaper/error.h"
#include "shape/elimination.h"

namespace modeshaper::shape::internal {
namespace {

constexpr double kMaxJacobianWork = 2e10;  // entries x parameters x min(...) of the SVD

// Row treatments: kinematic (embedded in the eigenvectors) or counted.
void TreatRows(const Eigen::MatrixXd& a, const std::vector<int>& entries_per_row, const KinematicRows& k,
               const std::vector<std::string>& names, Structure* s) {
  const int n = static_cast<int>(a.rows());
  auto kinematic_source = [&](int i) {
    if (entries_per_row[static_cast<std::size_t>(i)] > 0) return -1;
    int src = -1, count = 0;
    for (int j = 0; j < n; ++j)
      if (a(i, j) != 0.0) {
        src = j;
        ++count;
      }
    return count == 1 && src != i ? src : -1;
  };
  s->rows.assign(static_cast<std::size_t>(n), RowInfo{});
  for (int i = 0; i < n; ++i) {
    s->rows[static_cast<std::size_t>(i)].name = names[static_cast<std::size_t>(i)];
    s->rows[static_cast<std::size_t>(i)].treatment = RowTreatment::kCounted;
  }
  auto embed = [&](int i, int src) {
    s->rows[static_cast<std::size_t>(i)].treatment = RowTreatment::kKinematicEmbedded;
    s->rows[static_cast<std::size_t>(i)].derived_from = src;
  };
  if (k.mode == KinematicMode::kAuto) {
    for (int i = 0; i < n; ++i)
      if (int src = kinematic_source(i); src >= 0) embed(i, src);
  } else if (k.mode == KinematicMode::kListed) {
    for (std::size_t q = 0; q < k.rows.size(); ++q) {
      const int i = k.rows[q];
      const int src = kinematic_source(i);
      if (src < 0) {
        throw JobError(ErrorCode::kInvalidSpec, k.paths[q],
                       k.paths[q] + " = " + std::to_string(i + 1) +
                           ": row is not kinematic (needs no free entry and exactly one fixed nonzero "
                           "c z_j, j != i)");
      }
      embed(i, src);
    }
  }
}

std::vector<std::string> StateNames(const models::PlantModel& m) {
  std::vector<std::string> names;
  for (const auto& st : m.state_info()) names.push_back(st.name);
  return names;
}

// Reduced row echelon form of a basis of the constraint space, so that derived constraints read
// as "this entry follows from those".
Eigen::MatrixXd Rref(Eigen::MatrixXd c, double tol) {
  const Eigen::Index r = c.rows();
  std::vector<bool> used(static_cast<std::size_t>(c.cols()), false);
  for (Eigen::Index k = 0; k < r; ++k) {
    Eigen::Index p = -1;
    double best = tol;
    for (Eigen::Index j = 0; j < c.cols(); ++j)
      if (!used[static_cast<std::size_t>(j)] && std::abs(c(k, j)) > best) {
        best = std::abs(c(k, j));
        p = j;
      }
    if (p < 0) continue;
    used[static_cast<std::size_t>(p)] = true;
    c.row(k) /= c(k, p);
    for (Eigen::Index q = 0; q < r; ++q)
      if (q != k && c(q, p) != 0.0) c.row(q) -= c(q, p) * c.row(k);
  }
  return (c.array().abs() < 1e-12).select(0.0, c);
}

}  // namespace

void CheckJacobianSize(const models::PlantModel& model, const std::string& path) {
  const double entries = static_cast<double>(model.states()) * model.states();
  const double params = model.parameter_count();
  const double work = entries * params * std::min(entries, params);
  if (work > kMaxJacobianWork) {
    throw JobError(ErrorCode::kTooLarge, path,
                   path + ": deriving the structure of a " + std::to_string(model.states()) + "-state model with " +
                       std::to_string(model.parameter_count()) +
                       " parameters needs an SVD beyond the engine's limit; give the structure as an "
                       "affine model instead");
  }
}

Structure StructureFromJacobian(const models::PlantModel& model, const Eigen::VectorXd& p,
                                const std::vector<bool>& held, double rank_tolerance,
                                const KinematicRows& kinematic, JacobianDiagnostics* diag) {
  const int n = model.states();
  const models::Derivatives d = model.Differentiate(p);
  std::vector<int> params;
  for (int k = 0; k < model.parameter_count(); ++k)
    if (!held[static_cast<std::size_t>(k)]) params.push_back(k);
  const Eigen::MatrixXd dense = Eigen::MatrixXd(d.jacobian);
  Eigen::MatrixXd jp(n * n, static_cast<Eigen::Index>(params.size()));
  for (std::size_t c = 0; c < params.size(); ++c) {
    const double scale = p(params[c]) != 0.0 ? std::abs(p(params[c])) : 1.0;  // parameter-sized steps
    jp.col(static_cast<Eigen::Index>(c)) = dense.col(params[c]) * scale;
  }
  Structure s;
  s.states = n;
  s.source = "jacobian";
  std::vector<int> entries_per_row(static_cast<std::size_t>(n), 0);
  std::vector<Eigen::Index> rows_of_entry;
  for (int e = 0; e < n * n; ++e) {
    const double norm = jp.row(e).norm();
    if (norm == 0.0) continue;
    s.entries.emplace_back(e / n, e % n);
    ++entries_per_row[static_cast<std::size_t>(e / n)];
    rows_of_entry.push_back(e);
  }
  const auto ne = static_cast<Eigen::Index>(rows_of_entry.size());
  Eigen::MatrixXd j(ne, jp.cols());
  for (Eigen::Index k = 0; k < ne; ++k) j.row(k) = jp.row(rows_of_entry[static_cast<std::size_t>(k)]).normalized();

  JacobianDiagnostics dg;
  dg.parameters_used = static_cast<int>(params.size());
  dg.row_rank.assign(static_cast<std::size_t>(n), 0);
  Eigen::MatrixXd null_basis(0, ne);
  if (ne > 0 && j.cols() > 0) {
    Eigen::BDCSVD<Eigen::MatrixXd> svd(j, Eigen::ComputeFullU);
    const Eigen::VectorXd& sv = svd.singularValues();
    dg.sigma_max = sv(0);
    int r = 0;
    while (r < sv.size() && sv(r) > rank_tolerance * sv(0)) ++r;
    dg.rank = r;
    dg.sigma_last_kept = r > 0 ? sv(r - 1) / sv(0) : 0.0;
    dg.sigma_first_dropped = r < sv.size() ? sv(r) / sv(0) : 0.0;
    null_basis = svd.matrixU().rightCols(ne - r).transpose();
    // Per row of A~: free parameters = rank of that row's part of J (eq. 112 before ties).
    for (int i = 0; i < n; ++i) {
      std::vector<Eigen::Index> mine;
      for (Eigen::Index k = 0; k < ne; ++k)
        if (s.entries[static_cast<std::size_t>(k)].first == i) mine.push_back(k);
      if (mine.empty()) continue;
      Eigen::MatrixXd block(static_cast<Eigen::Index>(mine.size()), j.cols());
      for (std::size_t q = 0; q < mine.size(); ++q) block.row(static_cast<Eigen::Index>(q)) = j.row(mine[q]);
      Eigen::JacobiSVD<Eigen::MatrixXd> bs(block);
      const Eigen::VectorXd& bv = bs.singularValues();
      int rr = 0;
      while (rr < bv.size() && bv(rr) > rank_tolerance * sv(0)) ++rr;
      dg.row_rank[static_cast<std::size_t>(i)] = rr;
    }
  } else if (ne > 0) {
    null_basis = Eigen::MatrixXd::Identity(ne, ne);  // nothing moves: every entry is tied down
  }
  const Eigen::MatrixXd rref = Rref(null_basis, 1e-9);
  for (Eigen::Index k = 0; k < rref.rows(); ++k) {
    StructureConstraint c;
    for (Eigen::Index e = 0; e < ne; ++e)
      if (rref(k, e) != 0.0) c.terms.emplace_back(static_cast<int>(e), rref(k, e));
    if (!c.terms.empty()) s.constraints.push_back(std::move(c));
  }
  TreatRows(d.a, entries_per_row, kinematic, StateNames(model), &s);
  if (diag != nullptr) *diag = std::move(dg);
  return s;
}

Structure StructureFromAffine(const models::AffineModel& model, const Eigen::VectorXd& p,
                              const std::vector<bool>& held, const KinematicRows& kinematic) {
  const int n = model.states();
  Structure s;
  s.states = n;
  s.source = "given";
  const auto& free = model.free_entries();
  std::vector<int> entry_of_param(free.size(), -1);
  std::vector<int> entries_per_row(static_cast<std::size_t>(n), 0);
  for (std::size_t k = 0; k < free.size(); ++k) {
    if (held[k]) continue;
    entry_of_param[k] = static_cast<int>(s.entries.size());
    s.entries.push_back(free[k]);
    ++entries_per_row[static_cast<std::size_t>(free[k].first)];
  }
  for (const auto& eq : model.equalities()) {
    StructureConstraint c;
    c.label = eq.label;
    c.rhs = eq.rhs;
    for (const auto& [param, coef] : eq.terms) {
      const int e = entry_of_param[static_cast<std::size_t>(param)];
      if (e < 0) c.rhs -= coef * p(param);
      else c.terms.emplace_back(e, coef);
    }
    s.constraints.push_back(std::move(c));
  }
  TreatRows(model.ClosedLoop(p), entries_per_row, kinematic, StateNames(model), &s);
  return s;
}

Structure BuildStructure(const models::PlantModel& model, const Eigen::VectorXd& p, const std::vector<bool>& held,
                         const StructureOptions& options, JacobianDiagnostics* diag) {
  if (const auto* affine = dynamic_cast<const models::AffineModel*>(&model)) {
    return StructureFromAffine(*affine, p, held, options.kinematic);
  }
  return StructureFromJacobian(model, p, held, options.rank_tolerance, options.kinematic, diag);
}

Eigen::VectorXd GenericPoint(const models::PlantModel& model, const Eigen::VectorXd& base, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.5, 1.5);
  Eigen::VectorXd p = base;
  for (int i = 0; i < model.parameter_count(); ++i) {
    const auto& info = model.parameters()[static_cast<std::size_t>(i)];
    double v = (base(i) != 0.0 ? base(i) : 1.0) * unit(rng);
    if (!(v > info.lower && v < info.upper)) v = base(i);
    p(i) = v;
  }
  return p;
}

void CheckConsistency(const Structure& s, double tolerance) {
  const auto m = static_cast<Eigen::Index>(s.constraints.size());
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(m, static_cast<Eigen::Index>(s.entries.size()));
  Eigen::VectorXd rhs(m);
  for (Eigen::Index k = 0; k < m; ++k) {
    for (const auto& [e, coef] : s.constraints[static_cast<std::size_t>(k)].terms) c(k, e) += coef;
    rhs(k) = s.constraints[static_cast<std::size_t>(k)].rhs;
  }
  const Elimination el = EliminateInOrder(c, rhs, tolerance);
  if (el.inconsistent < 0) return;
  const auto& bad = s.constraints[static_cast<std::size_t>(el.inconsistent)];
  const std::string what = bad.terms.empty() ? "involves only fixed entries and does not hold"
                                             : "contradicts the equalities before it";
  throw JobError(ErrorCode::kInconsistentConstraints, bad.label,
                 bad.label + ": " + what + " (residual " + std::to_string(el.inconsistent_residual) + ")");
}

}  // namespace modeshaper::shape::internal
