// Dense Bunch-Kaufman LDL^T linear solver for Ipopt's KKT systems (see dense_kkt_solver.h).
#include "optimize/dense_kkt_solver.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

extern "C" {
// LAPACK (reference, linked through Ipopt's pkg-config): symmetric indefinite factorization
// and solve. The trailing size_t is gfortran's hidden length of the character argument.
void dsytrf_(const char* uplo, const int* n, double* a, const int* lda, int* ipiv, double* work, const int* lwork,
             int* info, std::size_t uplo_len);
void dsytrs_(const char* uplo, const int* n, const int* nrhs, const double* a, const int* lda, const int* ipiv,
             double* b, const int* ldb, int* info, std::size_t uplo_len);
}

namespace modeshaper::optimize::internal {
namespace {

using Ipopt::ESymSolverStatus;
using Ipopt::Index;

// The contract is MA27's (IpMa27TSolverInterface.cpp): triplets with 1-based indices of one
// triangle, duplicates summed; the factorization reports the number of negative eigenvalues,
// counts a numerically zero pivot as singular, and answers WRONG_INERTIA when asked to check
// a count that differs.
class DenseLdlInterface : public Ipopt::SparseSymLinearSolverInterface {
 public:
  bool InitializeImpl(const Ipopt::OptionsList&, const std::string&) override { return true; }

  ESymSolverStatus InitializeStructure(Index dim, Index nonzeros, const Index* ia, const Index* ja) override {
    dim_ = dim;
    values_.assign(static_cast<std::size_t>(nonzeros), 0.0);
    for (Index k = 0; k < nonzeros; ++k)
      if (ia[k] < 1 || ia[k] > dim || ja[k] < 1 || ja[k] > dim) return Ipopt::SYMSOLVER_FATAL_ERROR;
    a_.assign(static_cast<std::size_t>(dim) * static_cast<std::size_t>(dim), 0.0);
    ipiv_.assign(static_cast<std::size_t>(dim), 0);
    factored_ = false;
    return Ipopt::SYMSOLVER_SUCCESS;
  }

  double* GetValuesArrayPtr() override { return values_.data(); }

  ESymSolverStatus MultiSolve(bool new_matrix, const Index* ia, const Index* ja, Index nrhs, double* rhs_vals,
                              bool check_NegEVals, Index numberOfNegEVals) override {
    if (new_matrix || !factored_) {
      const ESymSolverStatus s = Factorize(ia, ja);
      if (s != Ipopt::SYMSOLVER_SUCCESS) return s;
      if (check_NegEVals && numberOfNegEVals != negevals_) return Ipopt::SYMSOLVER_WRONG_INERTIA;
    }
    if (dim_ == 0 || nrhs == 0) return Ipopt::SYMSOLVER_SUCCESS;
    int info = 0;
    dsytrs_("L", &dim_, &nrhs, a_.data(), &dim_, ipiv_.data(), rhs_vals, &dim_, &info, 1);
    return info == 0 ? Ipopt::SYMSOLVER_SUCCESS : Ipopt::SYMSOLVER_FATAL_ERROR;
  }

  Index NumberOfNegEVals() const override { return negevals_; }
  // Bunch-Kaufman pivoting has no tolerance to tighten.
  bool IncreaseQuality() override { return false; }
  bool ProvidesInertia() const override { return true; }
  EMatrixFormat MatrixFormat() const override { return Triplet_Format; }

 private:
  ESymSolverStatus Factorize(const Index* ia, const Index* ja) {
    factored_ = false;
    negevals_ = 0;
    if (dim_ == 0) {
      factored_ = true;
      return Ipopt::SYMSOLVER_SUCCESS;
    }
    const auto n = static_cast<std::size_t>(dim_);
    std::fill(a_.begin(), a_.end(), 0.0);
    double scale = 0;
    for (std::size_t k = 0; k < values_.size(); ++k) {
      const auto i = static_cast<std::size_t>(ia[k] - 1), j = static_cast<std::size_t>(ja[k] - 1);
      const double v = values_[k];
      if (!std::isfinite(v)) return Ipopt::SYMSOLVER_FATAL_ERROR;
      // Lower triangle, column-major: row max(i, j), column min(i, j).
      a_[std::min(i, j) * n + std::max(i, j)] += v;
    }
    for (double v : a_) scale = std::max(scale, std::abs(v));
    int info = 0, lwork = -1;
    double query = 0;
    dsytrf_("L", &dim_, a_.data(), &dim_, ipiv_.data(), &query, &lwork, &info, 1);
    lwork = std::max(1, static_cast<int>(query));
    work_.resize(static_cast<std::size_t>(lwork));
    dsytrf_("L", &dim_, a_.data(), &dim_, ipiv_.data(), work_.data(), &lwork, &info, 1);
    if (info < 0) return Ipopt::SYMSOLVER_FATAL_ERROR;
    if (info > 0) return Ipopt::SYMSOLVER_SINGULAR;  // an exactly zero pivot
    // Inertia from D's 1x1 and 2x2 blocks (Sylvester); a pivot below round-off of the matrix'
    // scale counts as singular, as MA27's rank test would.
    const double zero = static_cast<double>(n) * std::numeric_limits<double>::epsilon() * scale;
    for (std::size_t k = 0; k < n; ++k) {
      const double d = a_[k * n + k];
      if (ipiv_[k] > 0) {
        if (std::abs(d) <= zero) return Ipopt::SYMSOLVER_SINGULAR;
        if (d < 0) ++negevals_;
        continue;
      }
      // 2x2 block [d b; b e] in rows k, k+1 (ipiv negative for both).
      const double b = a_[k * n + k + 1], e = a_[(k + 1) * n + k + 1];
      const double mean = 0.5 * (d + e), radius = std::hypot(0.5 * (d - e), b);
      const double lo = mean - radius, hi = mean + radius;
      if (std::abs(lo) <= zero || std::abs(hi) <= zero) return Ipopt::SYMSOLVER_SINGULAR;
      negevals_ += (lo < 0) + (hi < 0);
      ++k;
    }
    factored_ = true;
    return Ipopt::SYMSOLVER_SUCCESS;
  }

  int dim_ = 0;
  std::vector<double> values_, a_, work_;
  std::vector<int> ipiv_;
  Index negevals_ = 0;
  bool factored_ = false;
};

}  // namespace

Ipopt::SmartPtr<Ipopt::AlgorithmBuilder> MakeDenseKktAlgorithmBuilder() {
  Ipopt::SmartPtr<Ipopt::SparseSymLinearSolverInterface> dense = new DenseLdlInterface();
  Ipopt::SmartPtr<Ipopt::SymLinearSolver> solver = new Ipopt::TSymLinearSolver(dense, nullptr);
  Ipopt::SmartPtr<Ipopt::AugSystemSolver> aug = new Ipopt::StdAugSystemSolver(*solver);
  return new Ipopt::AlgorithmBuilder(aug);
}

}  // namespace modeshaper::optimize::internal
