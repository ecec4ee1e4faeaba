// Dense Bunch-Kaufman LDL^T behind Ipopt's MA27 entry points (see dense_ma27.h).
#include "optimize/dense_ma27.h"

#include <coin/HSLLoader.h>
#include <coin/IpOptionsList.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <mutex>
#include <vector>

extern "C" {
// LAPACK: symmetric indefinite factorization and solve. The trailing size_t is gfortran's
// hidden length of the character argument.
void dsytrf_(const char* uplo, const int* n, double* a, const int* lda, int* ipiv, double* work, const int* lwork,
             int* info, std::size_t uplo_len);
void dsytrs_(const char* uplo, const int* n, const int* nrhs, const double* a, const int* lda, const int* ipiv,
             double* b, const int* ldb, int* info, std::size_t uplo_len);
}

namespace modeshaper::optimize::internal {
namespace {

// IW layout after ma27bd: [N, state, pivots(N)]; state 1 = factorized.
constexpr int kIwHeader = 2;
constexpr int kFactorized = 1;
// MA27's INFO array has 20 entries; Ipopt reads INFO(1), (2), (5), (6), (12), (13), (15).
constexpr int kInfoLength = 20;

std::size_t Sq(int n) { return static_cast<std::size_t>(n) * static_cast<std::size_t>(n); }

void ClearInfo(ipfint* info) { std::fill(info, info + kInfoLength, 0); }

extern "C" {

void DenseMa27Id(ipfint* icntl, double* cntl) {
  std::fill(icntl, icntl + 30, 0);
  std::fill(cntl, cntl + 5, 0.0);
}

void DenseMa27Ad(ipfint* n, ipfint* nz, const ipfint* irn, const ipfint* icn, ipfint* /*iw*/, ipfint* /*liw*/,
                 ipfint* /*ikeep*/, ipfint* /*iw1*/, ipfint* nsteps, ipfint* /*iflag*/, ipfint* /*icntl*/,
                 double* /*cntl*/, ipfint* info, double* ops) {
  ClearInfo(info);
  *nsteps = 1;
  *ops = 0;
  if (*n < 1 || *nz < 0) {
    info[0] = -1;  // MA27: N out of range
    info[1] = *n;
    return;
  }
  int out_of_range = 0;
  for (ipfint k = 0; k < *nz; ++k)
    if (irn[k] < 1 || irn[k] > *n || icn[k] < 1 || icn[k] > *n) ++out_of_range;
  if (out_of_range > 0) {
    info[0] = 1;  // MA27's warning for out-of-range entries; Ipopt stops on it
    info[1] = out_of_range;
    return;
  }
  const double flops = static_cast<double>(*n) * static_cast<double>(*n) * static_cast<double>(*n) / 3.0;
  *ops = flops;
  info[4] = static_cast<ipfint>(std::max<std::size_t>(Sq(*n), static_cast<std::size_t>(*nz)));  // NRLNEC
  info[5] = *n + kIwHeader + 1;                                                                  // NIRNEC
}

void DenseMa27Bd(ipfint* n, ipfint* nz, const ipfint* irn, const ipfint* icn, double* a, ipfint* la, ipfint* iw,
                 ipfint* liw, ipfint* /*ikeep*/, ipfint* /*nsteps*/, ipfint* maxfrt, ipfint* /*iw1*/,
                 ipfint* /*icntl*/, double* /*cntl*/, ipfint* info) {
  ClearInfo(info);
  const int dim = *n;
  *maxfrt = std::max(dim, 1);
  const std::size_t need_a = std::max<std::size_t>(Sq(dim), static_cast<std::size_t>(*nz));
  if (static_cast<std::size_t>(*la) < need_a) {
    info[0] = -4;
    info[1] = static_cast<ipfint>(need_a);
    return;
  }
  if (*liw < dim + kIwHeader) {
    info[0] = -3;
    info[1] = dim + kIwHeader + 1;
    return;
  }
  iw[0] = dim;
  iw[1] = 0;
  // Ipopt put the values in A(1..NZ); assemble them into A itself as a dense lower triangle.
  thread_local std::vector<double> values;
  thread_local std::vector<double> work;
  values.assign(a, a + *nz);
  const auto un = static_cast<std::size_t>(dim);
  std::fill(a, a + Sq(dim), 0.0);
  for (ipfint k = 0; k < *nz; ++k) {
    const double v = values[static_cast<std::size_t>(k)];
    if (!std::isfinite(v)) {
      info[0] = -5;  // no usable pivot: Ipopt treats it as singular and perturbs
      return;
    }
    const auto i = static_cast<std::size_t>(irn[k] - 1), j = static_cast<std::size_t>(icn[k] - 1);
    a[std::min(i, j) * un + std::max(i, j)] += v;  // column-major: row max, column min
  }
  double scale = 0;
  for (std::size_t c = 0; c < un; ++c)
    for (std::size_t r = c; r < un; ++r) scale = std::max(scale, std::abs(a[c * un + r]));

  int* ipiv = iw + kIwHeader;
  int lapack_info = 0, lwork = -1;
  double query = 0;
  dsytrf_("L", &dim, a, &dim, ipiv, &query, &lwork, &lapack_info, 1);
  lwork = std::max(1, static_cast<int>(query));
  work.resize(static_cast<std::size_t>(lwork));
  dsytrf_("L", &dim, a, &dim, ipiv, work.data(), &lwork, &lapack_info, 1);
  if (lapack_info < 0) {
    info[0] = -5;
    return;
  }
  // Inertia from D's 1x1 and 2x2 blocks (Sylvester's law). A pivot at round-off of the matrix'
  // scale counts as zero: the matrix is reported singular with the rank of the nonzero pivots.
  const double zero = static_cast<double>(dim) * std::numeric_limits<double>::epsilon() * scale;
  int negative = 0, rank = 0;
  for (std::size_t k = 0; k < un; ++k) {
    const double d = a[k * un + k];
    if (ipiv[k] > 0) {
      if (std::abs(d) > zero) ++rank;
      if (d < -zero) ++negative;
      continue;
    }
    // 2x2 block [d b; b e] in rows k, k+1 (both pivots negative).
    const double b = a[k * un + k + 1], e = a[(k + 1) * un + k + 1];
    const double mean = 0.5 * (d + e), radius = std::hypot(0.5 * (d - e), b);
    for (double ev : {mean - radius, mean + radius}) {
      if (std::abs(ev) > zero) ++rank;
      if (ev < -zero) ++negative;
    }
    ++k;
  }
  info[14] = negative;
  if (lapack_info > 0 || rank < dim) {
    info[0] = 3;  // singular; INFO(2) = rank, as MA27
    info[1] = rank;
    return;
  }
  iw[1] = kFactorized;
}

void DenseMa27Cd(ipfint* n, double* a, ipfint* /*la*/, ipfint* iw, ipfint* /*liw*/, double* /*w*/,
                 ipfint* /*maxfrt*/, double* rhs, ipfint* /*iw1*/, ipfint* /*nsteps*/, ipfint* /*icntl*/,
                 double* /*cntl*/) {
  // Ipopt calls this only after a successful ma27bd; anything else leaves RHS unchanged.
  if (iw[0] != *n || iw[1] != kFactorized) return;
  const int one = 1;
  int lapack_info = 0;
  dsytrs_("L", n, &one, a, n, iw + kIwHeader, rhs, n, &lapack_info, 1);
}

}  // extern "C"

}  // namespace

std::mutex& MumpsMutex() {
  static std::mutex mumps;
  return mumps;
}

void InstallDenseMa27() {
  static std::once_flag installed;
  std::call_once(installed, [] { LSL_setMA27(&DenseMa27Ad, &DenseMa27Bd, &DenseMa27Cd, &DenseMa27Id); });
}

void UseDenseMa27(Ipopt::OptionsList& options) {
  InstallDenseMa27();
  options.SetStringValue("linear_solver", "ma27");
  options.SetStringValue("linear_system_scaling", "none");
  options.SetNumericValue("ma27_la_init_factor", 1.0);
  options.SetNumericValue("ma27_liw_init_factor", 1.0);
  options.SetNumericValue("ma27_pivtolmax", 1e-8);
  options.SetNumericValue("ma27_pivtol", 1e-8);
}

}  // namespace modeshaper::optimize::internal
