// The dense solver behind Ipopt's MA27 entry points (optimize/dense_ma27.h), called the way
// Ipopt's Ma27TSolverInterface calls them: analysis, workspace from INFO(5)/INFO(6),
// factorization with the inertia in INFO(15), one solve per right-hand side.
#include <random>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "optimize/dense_ma27.h"

// Ipopt 3.11's HSL loader exports these and forwards them to the installed entry points.
extern "C" {
void ma27id_(int* icntl, double* cntl);
void ma27ad_(int* n, int* nz, const int* irn, const int* icn, int* iw, int* liw, int* ikeep, int* iw1, int* nsteps,
             int* iflag, int* icntl, double* cntl, int* info, double* ops);
void ma27bd_(int* n, int* nz, const int* irn, const int* icn, double* a, int* la, int* iw, int* liw, int* ikeep,
             int* nsteps, int* maxfrt, int* iw1, int* icntl, double* cntl, int* info);
void ma27cd_(int* n, double* a, int* la, int* iw, int* liw, double* w, int* maxfrt, double* rhs, int* iw1,
             int* nsteps, int* icntl, double* cntl);
}

namespace modeshaper::optimize {
namespace {

// A symmetric matrix as MA27 triplets: one triangle, 1-based, with some entries split into two
// duplicates that must be summed.
struct Triplets {
  int n = 0;
  std::vector<int> irn, icn;
  std::vector<double> val;
};

Triplets ToTriplets(const Eigen::MatrixXd& m, std::mt19937& rng) {
  Triplets t;
  t.n = static_cast<int>(m.rows());
  std::bernoulli_distribution split(0.3), upper(0.5);
  for (int j = 0; j < t.n; ++j)
    for (int i = j; i < t.n; ++i) {
      if (m(i, j) == 0.0) continue;
      const bool up = upper(rng);  // either triangle is accepted
      auto push = [&](double v) {
        t.irn.push_back((up ? j : i) + 1);
        t.icn.push_back((up ? i : j) + 1);
        t.val.push_back(v);
      };
      if (split(rng)) {
        push(0.25 * m(i, j));
        push(0.75 * m(i, j));
      } else {
        push(m(i, j));
      }
    }
  return t;
}

// A KKT matrix [H J'; J -delta I]: H positive definite (n x n), J (m x n) full rank; its inertia
// is n positive, m negative.
Eigen::MatrixXd Kkt(int n, int m, std::mt19937& rng, double delta = 0.0) {
  std::normal_distribution<double> g;
  Eigen::MatrixXd r(n, n), jac(m, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) r(i, j) = g(rng);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) jac(i, j) = g(rng);
  Eigen::MatrixXd k = Eigen::MatrixXd::Zero(n + m, n + m);
  k.topLeftCorner(n, n) = r * r.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
  k.bottomLeftCorner(m, n) = jac;
  k.topRightCorner(n, m) = jac.transpose();
  k.bottomRightCorner(m, m) = -delta * Eigen::MatrixXd::Identity(m, m);
  return k;
}

struct Factorization {
  int n = 0, nz = 0, la = 0, liw = 0, nsteps = 0, maxfrt = 0;
  int icntl[30] = {}, info[20] = {};
  double cntl[5] = {};
  std::vector<double> a;
  std::vector<int> iw, ikeep;
};

// Analysis then factorization, sizing the workspaces as Ipopt does (factor 1).
Factorization Factor(const Triplets& t, double la_factor = 1.0) {
  internal::InstallDenseMa27();
  Factorization f;
  f.n = t.n;
  f.nz = static_cast<int>(t.val.size());
  ma27id_(f.icntl, f.cntl);
  f.liw = 2 * (2 * f.nz + 3 * f.n + 1);
  f.iw.assign(static_cast<std::size_t>(f.liw), 0);
  f.ikeep.assign(static_cast<std::size_t>(3 * f.n), 0);
  std::vector<int> iw1(static_cast<std::size_t>(2 * f.n));
  int iflag = 0;
  double ops = 0;
  ma27ad_(&f.n, &f.nz, t.irn.data(), t.icn.data(), f.iw.data(), &f.liw, f.ikeep.data(), iw1.data(), &f.nsteps,
          &iflag, f.icntl, f.cntl, f.info, &ops);
  if (f.info[0] != 0) return f;
  f.liw = f.info[5];
  f.la = std::max(f.nz, static_cast<int>(la_factor * f.info[4]));
  f.iw.assign(static_cast<std::size_t>(f.liw), 0);
  f.a.assign(static_cast<std::size_t>(f.la), 0.0);
  std::copy(t.val.begin(), t.val.end(), f.a.begin());
  ma27bd_(&f.n, &f.nz, t.irn.data(), t.icn.data(), f.a.data(), &f.la, f.iw.data(), &f.liw, f.ikeep.data(),
          &f.nsteps, &f.maxfrt, iw1.data(), f.icntl, f.cntl, f.info);
  return f;
}

Eigen::VectorXd Solve(Factorization& f, const Eigen::VectorXd& b) {
  Eigen::VectorXd x = b;
  std::vector<double> w(static_cast<std::size_t>(f.maxfrt));
  std::vector<int> iw1(static_cast<std::size_t>(f.nsteps));
  ma27cd_(&f.n, f.a.data(), &f.la, f.iw.data(), &f.liw, w.data(), &f.maxfrt, x.data(), iw1.data(), &f.nsteps,
          f.icntl, f.cntl);
  return x;
}

TEST(DenseMa27, ReportsTheInertiaOfKktMatricesAndSolvesThem) {
  std::mt19937 rng(11);
  for (auto [n, m] : {std::pair{1, 0}, std::pair{6, 2}, std::pair{24, 9}, std::pair{40, 40}}) {
    const Eigen::MatrixXd k = Kkt(n, m, rng);
    Factorization f = Factor(ToTriplets(k, rng));
    ASSERT_EQ(f.info[0], 0) << n << "+" << m;
    EXPECT_EQ(f.info[14], m) << "negative eigenvalues, " << n << "+" << m;
    std::normal_distribution<double> g;
    Eigen::VectorXd b(n + m);
    for (int i = 0; i < n + m; ++i) b(i) = g(rng);
    const Eigen::VectorXd x = Solve(f, b);
    const Eigen::VectorXd expected = k.fullPivLu().solve(b);
    EXPECT_LT((x - expected).norm(), 1e-9 * (1 + expected.norm())) << n << "+" << m;
    EXPECT_LT((k * x - b).norm(), 1e-10 * (1 + b.norm())) << n << "+" << m;
  }
}

TEST(DenseMa27, CountsNegativeEigenvaluesOfIndefiniteHessians) {
  // A diagonal-free symmetric matrix with a known spectrum: Q diag(ev) Q'.
  std::mt19937 rng(5);
  const Eigen::VectorXd ev = (Eigen::VectorXd(7) << 3, -2, 0.5, -1e-3, 7, -4, 1).finished();
  std::normal_distribution<double> g;
  Eigen::MatrixXd r(7, 7);
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 7; ++j) r(i, j) = g(rng);
  const Eigen::MatrixXd q = r.householderQr().householderQ();
  const Eigen::MatrixXd m = q * ev.asDiagonal() * q.transpose();
  Factorization f = Factor(ToTriplets(m, rng));
  ASSERT_EQ(f.info[0], 0);
  EXPECT_EQ(f.info[14], 3);
}

TEST(DenseMa27, FlagsASingularMatrixWithItsRank) {
  std::mt19937 rng(3);
  Eigen::MatrixXd k = Kkt(8, 3, rng);
  // Make constraint 3 a copy of constraint 1: rank 10 of 11.
  k.row(10) = k.row(8);
  k.col(10) = k.col(8);
  k(10, 10) = 0;
  k(8, 10) = k(10, 8) = 0;
  Factorization f = Factor(ToTriplets(k, rng));
  EXPECT_EQ(f.info[0], 3);
  EXPECT_EQ(f.info[1], 10);
}

TEST(DenseMa27, AsksForTheRealWorkspaceItNeeds) {
  std::mt19937 rng(2);
  const Triplets t = ToTriplets(Kkt(10, 4, rng), rng);
  Factorization f = Factor(t, 0.5);
  EXPECT_EQ(f.info[0], -4);
  EXPECT_EQ(f.info[1], 14 * 14);
}

TEST(DenseMa27, RejectsIndicesOutsideTheMatrix) {
  std::mt19937 rng(2);
  Triplets t = ToTriplets(Kkt(4, 1, rng), rng);
  t.irn.push_back(6);
  t.icn.push_back(1);
  t.val.push_back(1.0);
  Factorization f = Factor(t);
  EXPECT_EQ(f.info[0], 1);
  EXPECT_EQ(f.info[1], 1);
}

TEST(DenseMa27, ReportsNonFiniteValuesAsNoUsablePivot) {
  std::mt19937 rng(2);
  Triplets t = ToTriplets(Kkt(4, 1, rng), rng);
  t.val[0] = std::nan("");
  Factorization f = Factor(t);
  EXPECT_EQ(f.info[0], -5);
}

}  // namespace
}  // namespace modeshaper::optimize
