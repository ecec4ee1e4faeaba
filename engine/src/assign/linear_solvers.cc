#include "assign/linear_solvers.h"

#include <SuiteSparseQR.hpp>
#include <umfpack.h>

#include <memory>
#include <vector>

namespace modeshaper::assign {
namespace {

constexpr double kUmfpackMinRcond = 1e-14;  // below this the LU is treated as singular

// One cholmod workspace per call; released on every path.
class Cholmod {
 public:
  Cholmod() { cholmod_l_start(&cc_); }
  ~Cholmod() { cholmod_l_finish(&cc_); }
  Cholmod(const Cholmod&) = delete;
  Cholmod& operator=(const Cholmod&) = delete;
  cholmod_common* cc() { return &cc_; }

  cholmod_sparse* Sparse(const SparseMatrix& a) {
    SparseMatrix c = a;
    c.makeCompressed();
    cholmod_sparse* s = cholmod_l_allocate_sparse(static_cast<size_t>(c.rows()), static_cast<size_t>(c.cols()),
                                                  static_cast<size_t>(c.nonZeros()), 1, 1, 0, CHOLMOD_REAL, &cc_);
    auto* p = static_cast<SuiteSparse_long*>(s->p);
    auto* i = static_cast<SuiteSparse_long*>(s->i);
    auto* x = static_cast<double*>(s->x);
    for (Eigen::Index k = 0; k <= c.cols(); ++k) p[k] = c.outerIndexPtr()[k];
    for (Eigen::Index k = 0; k < c.nonZeros(); ++k) {
      i[k] = c.innerIndexPtr()[k];
      x[k] = c.valuePtr()[k];
    }
    return s;
  }
  cholmod_dense* Dense(const Eigen::MatrixXd& m) {
    cholmod_dense* d = cholmod_l_allocate_dense(static_cast<size_t>(m.rows()), static_cast<size_t>(m.cols()),
                                                static_cast<size_t>(m.rows()), CHOLMOD_REAL, &cc_);
    Eigen::Map<Eigen::MatrixXd>(static_cast<double*>(d->x), m.rows(), m.cols()) = m;
    return d;
  }
  static Eigen::MatrixXd ToEigen(const cholmod_dense* d) {
    return Eigen::Map<const Eigen::MatrixXd>(static_cast<const double*>(d->x), static_cast<Eigen::Index>(d->nrow),
                                             static_cast<Eigen::Index>(d->ncol));
  }

 private:
  cholmod_common cc_;
};

double MaxColumnNorm(const SparseMatrix& a) {
  double best = 0;
  for (int k = 0; k < a.outerSize(); ++k) {
    double s = 0;
    for (SparseMatrix::InnerIterator it(a, k); it; ++it) s += it.value() * it.value();
    best = std::max(best, s);
  }
  return std::sqrt(best);
}

LinearSolve DenseQr(const SparseMatrix& j, const Eigen::VectorXd& b, double rank_tolerance) {
  LinearSolve out;
  out.used = LinearSolver::kDenseQr;
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr{Eigen::MatrixXd(j)};
  if (rank_tolerance > 0) qr.setThreshold(rank_tolerance);
  if (qr.rank() < j.cols()) return out;
  out.x = qr.solve(b);
  out.ok = out.x.allFinite();
  return out;
}

LinearSolve SparseQr(const SparseMatrix& j, const Eigen::VectorXd& b, double rank_tolerance) {
  LinearSolve out;
  out.used = LinearSolver::kSparseQr;
  Cholmod ch;
  cholmod_sparse* a = ch.Sparse(j);
  cholmod_dense* rhs = ch.Dense(b);
  cholmod_dense* x = SuiteSparseQR<double>(SPQR_ORDERING_DEFAULT, rank_tolerance > 0 ? rank_tolerance * MaxColumnNorm(j) : SPQR_DEFAULT_TOL, a, rhs, ch.cc());
  if (x != nullptr) {
    const auto rank = ch.cc()->SPQR_istat[4];
    out.x = Cholmod::ToEigen(x).col(0);
    out.ok = rank >= j.cols() && out.x.allFinite();
    cholmod_l_free_dense(&x, ch.cc());
  }
  cholmod_l_free_dense(&rhs, ch.cc());
  cholmod_l_free_sparse(&a, ch.cc());
  return out;
}

LinearSolve SparseLu(const SparseMatrix& j, const Eigen::VectorXd& b) {
  LinearSolve out;
  out.used = LinearSolver::kSparseLu;
  SparseMatrix c = j;
  c.makeCompressed();
  const auto n = static_cast<SuiteSparse_long>(c.rows());
  std::vector<SuiteSparse_long> ap(c.outerIndexPtr(), c.outerIndexPtr() + c.cols() + 1);
  std::vector<SuiteSparse_long> ai(c.innerIndexPtr(), c.innerIndexPtr() + c.nonZeros());
  double control[UMFPACK_CONTROL], info[UMFPACK_INFO];
  umfpack_dl_defaults(control);
  void* symbolic = nullptr;
  void* numeric = nullptr;
  if (umfpack_dl_symbolic(n, n, ap.data(), ai.data(), c.valuePtr(), &symbolic, control, info) != UMFPACK_OK) {
    umfpack_dl_free_symbolic(&symbolic);
    return out;
  }
  const int status = static_cast<int>(umfpack_dl_numeric(ap.data(), ai.data(), c.valuePtr(), symbolic, &numeric, control, info));
  umfpack_dl_free_symbolic(&symbolic);
  if (status == UMFPACK_OK && info[UMFPACK_RCOND] >= kUmfpackMinRcond) {
    out.x.resize(c.rows());
    if (umfpack_dl_solve(UMFPACK_A, ap.data(), ai.data(), c.valuePtr(), out.x.data(), b.data(), numeric, control, info) ==
        UMFPACK_OK) {
      out.ok = out.x.allFinite();
    }
  }
  umfpack_dl_free_numeric(&numeric);
  return out;
}

}  // namespace

RankInfo SparseQrRank(const SparseMatrix& a, double relative) {
  RankInfo out;
  Cholmod ch;
  cholmod_sparse* s = ch.Sparse(a);
  cholmod_sparse* r = nullptr;
  SuiteSparse_long* e = nullptr;
  const double tol = relative * MaxColumnNorm(a);
  const SuiteSparse_long rank = SuiteSparseQR<double>(SPQR_ORDERING_DEFAULT, tol, 0, s, &r, &e, ch.cc());
  out.rank = rank < 0 ? 0 : rank;
  out.tolerance = ch.cc()->SPQR_tol_used;
  cholmod_l_free_sparse(&r, ch.cc());
  if (e != nullptr) cholmod_l_free(static_cast<size_t>(a.cols()), sizeof(SuiteSparse_long), e, ch.cc());
  cholmod_l_free_sparse(&s, ch.cc());
  return out;
}

LinearSolve SolveLinear(const SparseMatrix& j, const Eigen::VectorXd& b, LinearSolver method, double rank_tolerance) {
  const bool square = j.rows() == j.cols();
  switch (method) {
    case LinearSolver::kDenseQr: return DenseQr(j, b, rank_tolerance);
    case LinearSolver::kSparseQr: return SparseQr(j, b, rank_tolerance);
    case LinearSolver::kSparseLu:
    case LinearSolver::kAuto: {
      if (square) {
        LinearSolve lu = SparseLu(j, b);
        if (lu.ok) return lu;
      }
      return SparseQr(j, b, rank_tolerance);  // tall systems and singular LU fall back to QR
    }
  }
  return {};
}

std::string ToString(LinearSolver s) {
  switch (s) {
    case LinearSolver::kAuto: return "auto";
    case LinearSolver::kDenseQr: return "dense_qr";
    case LinearSolver::kSparseLu: return "sparse_lu";
    case LinearSolver::kSparseQr: return "sparse_qr";
  }
  return "auto";
}

}  // namespace modeshaper::assign
