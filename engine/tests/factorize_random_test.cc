// Structures whose solution is known by construction: A~ = X L X^-1 from chosen eigenstates,
// then part of it hidden (made free) and tied by equalities that A~ satisfies.
#include <random>

#include <gtest/gtest.h>

#include "modeshaper/assign/case_studies.h"

namespace modeshaper::assign {
namespace {

struct Known {
  DualDomainProblem problem;
  Eigen::MatrixXd a;
};

Known RandomAffine(int n, double free_fraction, int equalities, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  std::uniform_real_distribution<double> u(0, 1);
  const int h = n / 2;
  Eigen::MatrixXcd x(n, h);
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < h; ++k) x(i, k) = {g(rng), g(rng)};
  Eigen::VectorXcd l(h);
  for (int k = 0; k < h; ++k) l(k) = {-0.05 * (k + 1), 1.0 + k + 0.3 * u(rng)};
  Eigen::MatrixXcd xt(n, n);
  xt << x, x.conjugate();
  Eigen::VectorXcd lt(n);
  lt << l, l.conjugate();
  Known out;
  out.a = (xt * lt.asDiagonal() * xt.inverse()).real();
  AffineStructure& s = out.problem.structure;
  s.n = n;
  s.values = out.a;
  for (int e = 0; e < n * n; ++e)
    if (u(rng) < free_fraction) s.free.push_back(e);
  const auto nf = static_cast<Eigen::Index>(s.free.size());
  s.equality = Eigen::MatrixXd::Zero(equalities, nf);
  Eigen::VectorXd af(nf);
  for (Eigen::Index f = 0; f < nf; ++f) af(f) = out.a(s.free[f] / n, s.free[f] % n);
  for (int q = 0; q < equalities; ++q) {
    for (int t = 0; t < 3; ++t) s.equality(q, static_cast<Eigen::Index>(u(rng) * nf)) = g(rng);
    s.labels.push_back("equality " + std::to_string(q));
  }
  s.rhs = s.equality * af;
  out.problem.eigenvalues = l;
  out.problem.eigenvectors = x;
  out.problem.magnitudes = Magnitudes::kUnit;
  return out;
}

class KnownStructure : public ::testing::TestWithParam<std::tuple<int, std::uint64_t>> {};

TEST_P(KnownStructure, RecoversTheHiddenEntriesFromAPerturbedStart) {
  const auto [n, seed] = GetParam();
  Known k = RandomAffine(n, 0.6, 2, seed);
  std::mt19937_64 rng(seed + 7);
  std::normal_distribution<double> g(0, 1);
  k.problem.initial_a = k.a + 0.02 * Eigen::MatrixXd::NullaryExpr(n, n, [&] { return g(rng); });
  const FactorizeReport r = Factorize(k.problem, FactorizeOptions{});
  ASSERT_EQ(r.status, SolveStatus::kConverged) << r.message;
  EXPECT_EQ(r.jacobian_rank, r.jacobian_cols);
  // Eigen's eigenvalues of a random non-normal A~ carry cond(X) * eps of error.
  EXPECT_LT(r.eigenvalue_error, 1e-7);
  EXPECT_LT(r.assigned_element_error, 1e-7);
  // Full rank at the solution: it is locally unique, so Newton lands on A~_true.
  EXPECT_LT((r.a - k.a).cwiseAbs().maxCoeff(), 1e-7 * std::max(1.0, k.a.cwiseAbs().maxCoeff()));
  // The fixed entries never move and the equalities hold.
  for (int e = 0; e < n * n; ++e) {
    if (std::find(k.problem.structure.free.begin(), k.problem.structure.free.end(), e) == k.problem.structure.free.end()) {
      EXPECT_EQ(r.a(e / n, e % n), k.a(e / n, e % n));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Sizes, KnownStructure,
                         ::testing::Combine(::testing::Values(4, 6, 10, 16), ::testing::Values(1u, 2u, 3u)));
// Larger N through the sparse path and the block null space (20 eigenvalue pairs, 3,280 unknowns).
INSTANTIATE_TEST_SUITE_P(Large, KnownStructure, ::testing::Combine(::testing::Values(40), ::testing::Values(1u)));

TEST(DualDomain, ConvergesFromTheNominalDesignOnARandomMassChain) {
  for (int n : {6, 12, 20}) {
    KnownMassChain c = RandomMassChain(n, 11);
    const FactorizeReport r = Factorize(c.problem, FactorizeOptions{});
    ASSERT_EQ(r.status, SolveStatus::kConverged) << "N = " << n << ": " << r.message;
    EXPECT_LT(r.eigenvalue_error, 1e-9) << n;
    EXPECT_LT(r.assigned_element_error, 1e-8) << n;
  }
}

TEST(DualDomain, SkipsElementsTheKinematicRowsImply) {
  // Mass chain eigenvectors obey x_velocity = lambda x_position; with the kinematic rows fixed
  // the imaginary parts of a fully assigned mode follow from its real parts.
  KnownMassChain c = RandomMassChain(8, 5);
  const FactorizeReport r = Factorize(c.problem, FactorizeOptions{});
  ASSERT_EQ(r.status, SolveStatus::kConverged) << r.message;
  ASSERT_FALSE(r.implied.empty());
  EXPECT_EQ(r.implied.front().mode, 0);
  // Mode 1 has N = 8 independent real numbers (its positions' real and imaginary parts; the
  // velocities follow), one of them fixed by |x_1| = 1: the fill assigns the other 7.
  int mode1 = 0;
  for (const auto& e : r.assigned) mode1 += e.mode == 0;
  EXPECT_EQ(mode1, 7);
}

TEST(DualDomain, SparseAndDensePathsAgreeOnALargerChain) {
  KnownMassChain c = RandomMassChain(30, 3);
  FactorizeOptions dense, sparse;
  dense.linear_solver = LinearSolver::kDenseQr;
  sparse.linear_solver = LinearSolver::kSparseLu;
  const FactorizeReport a = Factorize(c.problem, dense), b = Factorize(c.problem, sparse);
  ASSERT_EQ(a.status, SolveStatus::kConverged) << a.message;
  ASSERT_EQ(b.status, SolveStatus::kConverged) << b.message;
  EXPECT_EQ(a.assigned.size(), b.assigned.size());
  EXPECT_LT((a.a - b.a).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_EQ(b.linear_solver_used, "sparse_lu");
}

TEST(DualDomain, ReportsIterationLimitWithoutPretendingToConverge) {
  KnownMassChain c = RandomMassChain(20, 2);
  FactorizeOptions o;
  o.max_iterations = 1;
  const FactorizeReport r = Factorize(c.problem, o);
  EXPECT_EQ(r.status, SolveStatus::kIterationLimit);
  ASSERT_EQ(r.iterations.size(), 1u);
  EXPECT_GT(r.iterations.back().step, o.step_tolerance);
}

}  // namespace
}  // namespace modeshaper::assign
