// The structure of A~ (eq. 57 / 72) from a plant model: fixed entries, free entries and the
// linear equalities among the free ones, checked for consistency before any numerics.
#include <algorithm>
#include <random>
#include <set>

#include "modeshaper/assign/factorize.h"
#include "modeshaper/error.h"
#include "modeshaper/models/plant_model.h"
#include "models/affine_model.h"

namespace modeshaper::assign {
namespace {

constexpr double kKernelClean = 1e-12;     // drop round-off in null-space vectors
constexpr double kLinearityTolerance = 1e-8;

Eigen::MatrixXd FreeRows(const Eigen::SparseMatrix<double>& jac, const std::vector<int>& free) {
  Eigen::MatrixXd dense = Eigen::MatrixXd(jac);
  Eigen::MatrixXd out(static_cast<Eigen::Index>(free.size()), dense.cols());
  for (std::size_t k = 0; k < free.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = dense.row(free[k]);
  return out;
}

Eigen::VectorXd FreeValues(const Eigen::MatrixXd& a, const std::vector<int>& free) {
  const auto n = a.cols();
  Eigen::VectorXd v(static_cast<Eigen::Index>(free.size()));
  for (std::size_t k = 0; k < free.size(); ++k) v(static_cast<Eigen::Index>(k)) = a(free[k] / n, free[k] % n);
  return v;
}

// A generic point near p inside the limits, for checking that the dependencies are linear.
Eigen::VectorXd GenericPoint(const models::PlantModel& m, const Eigen::VectorXd& p) {
  std::mt19937_64 rng(0xfac7);
  std::uniform_real_distribution<double> u(0.7, 1.3);
  Eigen::VectorXd q = p;
  for (Eigen::Index i = 0; i < q.size(); ++i) {
    const auto& info = m.parameters()[static_cast<std::size_t>(i)];
    const double base = p(i) != 0.0 ? p(i) : 0.5;
    q(i) = std::clamp(base * u(rng), info.lower, info.upper);
  }
  return q;
}

// Keeps independent rows; throws when a dependent row contradicts the others.
void Reduce(AffineStructure* s, const std::string& path) {
  if (s->equality.rows() == 0) return;
  const Eigen::MatrixXd& e = s->equality;
  const double scale = std::max({1.0, e.cwiseAbs().maxCoeff(), s->rhs.cwiseAbs().maxCoeff()});
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(e.transpose());
  qr.setThreshold(1e-10);
  const Eigen::Index r = qr.rank();
  std::vector<Eigen::Index> keep;
  for (Eigen::Index k = 0; k < r; ++k) keep.push_back(qr.colsPermutation().indices()(k));
  std::sort(keep.begin(), keep.end());
  Eigen::MatrixXd ek(static_cast<Eigen::Index>(keep.size()), e.cols());
  Eigen::VectorXd rk(static_cast<Eigen::Index>(keep.size()));
  for (std::size_t k = 0; k < keep.size(); ++k) {
    ek.row(static_cast<Eigen::Index>(k)) = e.row(keep[k]);
    rk(static_cast<Eigen::Index>(k)) = s->rhs(keep[k]);
  }
  const Eigen::VectorXd a = ek.completeOrthogonalDecomposition().solve(rk);
  const Eigen::VectorXd miss = e * a - s->rhs;
  Eigen::Index worst = 0;
  if (miss.cwiseAbs().maxCoeff(&worst) > 1e-9 * scale) {
    const std::string& label = s->labels[static_cast<std::size_t>(worst)];
    throw JobError(ErrorCode::kInconsistentConstraints, label.rfind('/', 0) == 0 ? label : path,
                   label + ": contradicts the other equalities and fixed entries (misses by " +
                       std::to_string(miss(worst)) + " at their least-squares solution)");
  }
  std::vector<std::string> labels;
  for (Eigen::Index k = 0; k < e.rows(); ++k) {
    if (std::find(keep.begin(), keep.end(), k) == keep.end()) s->redundant.push_back(s->labels[static_cast<std::size_t>(k)]);
  }
  for (auto k : keep) labels.push_back(s->labels[static_cast<std::size_t>(k)]);
  s->equality = ek;
  s->rhs = rk;
  s->labels = labels;
}

}  // namespace

AffineStructure StructureFromModel(const models::PlantModel& model, const Eigen::VectorXd& p,
                                   const std::string& path) {
  AffineStructure s;
  s.n = model.states();
  const int n = s.n;
  const models::Derivatives d = model.Differentiate(p);
  s.values = d.a;
  const auto generic = model.FreeEntries();
  std::set<int> free;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (generic(i, j)) free.insert(i * n + j);
  for (int k = 0; k < d.jacobian.outerSize(); ++k)
    for (Eigen::SparseMatrix<double>::InnerIterator it(d.jacobian, k); it; ++it)
      if (it.value() != 0.0) free.insert(static_cast<int>(it.row()));
  s.free.assign(free.begin(), free.end());
  const auto nf = static_cast<Eigen::Index>(s.free.size());

  std::vector<Eigen::VectorXd> rows;
  std::vector<double> rhs;
  // The model's own equalities (affine ties), mapped from parameters to entries.
  if (const auto* affine = dynamic_cast<const models::AffineModel*>(&model)) {
    std::vector<int> entry_col(static_cast<std::size_t>(n * n), -1);
    for (std::size_t k = 0; k < s.free.size(); ++k) entry_col[static_cast<std::size_t>(s.free[k])] = static_cast<int>(k);
    for (const auto& eq : affine->equalities()) {
      Eigen::VectorXd row = Eigen::VectorXd::Zero(nf);
      for (auto [param, coef] : eq.terms) {
        const auto [r, c] = affine->free_entries()[static_cast<std::size_t>(param)];
        row(entry_col[static_cast<std::size_t>(r * n + c)]) += coef;
      }
      rows.push_back(row);
      rhs.push_back(eq.rhs);
      s.labels.push_back(eq.label);
    }
  }
  // Linear dependencies among the entries' derivatives: w^T d a_free / dp = 0.
  if (nf > 0 && d.jacobian.cols() > 0) {
    const Eigen::MatrixXd df = FreeRows(d.jacobian, s.free);
    Eigen::FullPivLU<Eigen::MatrixXd> lu(df.transpose());
    if (lu.dimensionOfKernel() > 0) {
      Eigen::MatrixXd w = lu.kernel();
      w = w.unaryExpr([](double v) { return std::abs(v) < kKernelClean ? 0.0 : v; });
      const Eigen::VectorXd a0 = FreeValues(d.a, s.free);
      const Eigen::VectorXd q = GenericPoint(model, p);
      const models::Derivatives dq = model.Differentiate(q);
      const Eigen::MatrixXd dfq = FreeRows(dq.jacobian, s.free);
      const Eigen::VectorXd aq = FreeValues(dq.a, s.free);
      for (Eigen::Index c = 0; c < w.cols(); ++c) {
        Eigen::VectorXd wc = w.col(c) / w.col(c).cwiseAbs().maxCoeff();
        const double drift = (dfq.transpose() * wc).cwiseAbs().maxCoeff() / std::max(1.0, dfq.cwiseAbs().maxCoeff());
        const double shift = std::abs(wc.dot(aq - a0)) / std::max(1.0, aq.cwiseAbs().maxCoeff());
        if (drift > kLinearityTolerance || shift > kLinearityTolerance) s.linearised = true;
        rows.push_back(wc);
        rhs.push_back(wc.dot(a0));
        s.labels.push_back("linear dependency " + std::to_string(c + 1) + " of the " + model.type() + " entries");
      }
    }
  }
  s.equality.resize(static_cast<Eigen::Index>(rows.size()), nf);
  s.rhs.resize(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t k = 0; k < rows.size(); ++k) {
    s.equality.row(static_cast<Eigen::Index>(k)) = rows[k].transpose();
    s.rhs(static_cast<Eigen::Index>(k)) = rhs[k];
  }
  Reduce(&s, path);
  return s;
}

}  // namespace modeshaper::assign
