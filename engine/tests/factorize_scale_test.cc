// The element selection at larger N: the block null space of the Jacobian, phase pinning,
// the conditioning fallback of the fill, and roots reached (or started at) with the Jacobian
// regular there.
#include <random>

#include <gtest/gtest.h>

#include "assign/block_null_space.h"
#include "modeshaper/assign/case_studies.h"

namespace modeshaper::assign {
namespace {

DualDomainProblem FullyFree(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  DualDomainProblem p;
  p.structure.n = n;
  p.structure.values = Eigen::MatrixXd::Zero(n, n);
  for (int e = 0; e < n * n; ++e) p.structure.free.push_back(e);
  p.structure.equality.resize(0, n * n);
  p.structure.rhs.resize(0);
  p.eigenvalues.resize(n / 2);
  p.eigenvectors.resize(n, n / 2);
  for (int k = 0; k < n / 2; ++k) {
    p.eigenvalues(k) = {-0.1 * (k + 1), 1.0 + k};
    for (int i = 0; i < n; ++i) p.eigenvectors(i, k) = {g(rng), g(rng)};
  }
  return p;
}

std::vector<int> AssignedPerMode(const FactorizeReport& r, int modes) {
  std::vector<int> count(static_cast<std::size_t>(modes), 0);
  for (const auto* list : {&r.assigned, &r.augmented})
    for (const auto& e : *list) ++count[static_cast<std::size_t>(e.mode)];
  return count;
}

TEST(BlockNullSpace, MatchesTheDenseNullSpaceOfTheJacobianOffTheRoot) {
  KnownMassChain c = RandomMassChain(10, 4);  // start: the nominal design, not a root
  DualDomainSystem sys(c.problem.structure, false);
  Eigen::VectorXd y = Eigen::VectorXd::Zero(sys.size());
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g(0, 1);
  for (int k = 0; k < sys.modes(); ++k) {
    y(sys.LambdaRe(k)) = c.problem.eigenvalues(k).real();
    y(sys.LambdaIm(k)) = c.problem.eigenvalues(k).imag();
    for (int i = 0; i < sys.n(); ++i) y(sys.XRe(k, i)) = g(rng), y(sys.XIm(k, i)) = g(rng);
    y(sys.Gamma(k)) = y(sys.Gamma(k + sys.modes())) = 1.0;
  }
  for (int i = 0; i < sys.n(); ++i)
    for (int j = 0; j < sys.n(); ++j) y(sys.Entry(i, j)) = c.problem.initial_a(i, j);
  const SparseMatrix j = sys.Jacobian(y);
  const BlockNullSpace ns = ComputeBlockNullSpace(sys, j, y, 1e-10, false);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd{Eigen::MatrixXd(j)};
  Eigen::Index rank = 0;
  for (Eigen::Index k = 0; k < svd.singularValues().size(); ++k) rank += svd.singularValues()(k) > 1e-10 * svd.singularValues()(0);
  EXPECT_EQ(ns.rank, rank);
  EXPECT_EQ(ns.z.cols(), j.cols() - rank);
  EXPECT_LT((Eigen::MatrixXd(j) * ns.z).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((ns.z.transpose() * ns.z - Eigen::MatrixXd::Identity(ns.z.cols(), ns.z.cols())).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(DualDomain, FullyFreeSixBySixAssignsThirtyThreeElementsAndConverges) {
  // F - N/2 = 36 - 3 elements: 11 per eigenvector (12 real numbers less its unit length).
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    for (bool zero_start : {false, true}) {
      for (LinearSolver solver : {LinearSolver::kDenseQr, LinearSolver::kSparseLu}) {
        DualDomainProblem p = FullyFree(6, seed);
        if (zero_start) p.initial_a = Eigen::MatrixXd::Zero(6, 6);
        FactorizeOptions o;
        o.linear_solver = solver;
        const FactorizeReport r = Factorize(p, o);
        ASSERT_EQ(r.status, SolveStatus::kConverged) << seed << " " << zero_start << ": " << r.message;
        EXPECT_EQ(r.assigned.size() + r.augmented.size(), 33u);
        EXPECT_EQ(r.jacobian_rank, r.jacobian_cols);
        EXPECT_LT(r.eigenvalue_error, 1e-9);
        EXPECT_EQ(AssignedPerMode(r, 3), (std::vector<int>{11, 11, 11}));
      }
    }
  }
}

TEST(DualDomain, StartingAtTheRootIsConvergedNotAStalledLineSearch) {
  // The default start X L X^-1 is the root itself here (the chain's structure contains it);
  // the line search cannot lower a residual at round-off level and used to report diverged.
  KnownMassChain c = RandomMassChain(50, 17);
  c.problem.initial_a.resize(0, 0);
  const FactorizeReport r = Factorize(c.problem, FactorizeOptions{});
  ASSERT_EQ(r.status, SolveStatus::kConverged) << r.message;
  EXPECT_EQ(r.jacobian_rank, r.jacobian_cols);
  EXPECT_LT(r.eigenvalue_error, 1e-9);
  EXPECT_LT((r.a - c.true_a).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(DualDomain, PinsEveryEigenvectorPhaseSoTheJacobianIsRegularAtTheRoot) {
  // Off the root the phase direction j*x_k is not in null(J), so a fill chosen there by
  // Figure 23's order (modes 1 and 2 fully, none of the others) left N/2 - 2 phases free and
  // Newton met a singular Jacobian near the root. Now every mode gets an element.
  for (int n : {20, 40}) {
    KnownMassChain c = RandomMassChain(n, 17);  // nominal start, off the root
    const FactorizeReport r = Factorize(c.problem, FactorizeOptions{});
    ASSERT_EQ(r.status, SolveStatus::kConverged) << n << ": " << r.message;
    for (int count : AssignedPerMode(r, n / 2)) EXPECT_GE(count, 1) << n;
    EXPECT_EQ(r.message.find("singular"), std::string::npos) << r.message;
  }
}

TEST(DualDomain, PivotsTheFillWhenFigure23OrderLeavesItIllConditioned) {
  // Random chains at N = 40 have localised modes: the first elements of a mode that lives at
  // the far end barely matter, and the literal order makes the Jacobian singular at the root.
  KnownMassChain c = RandomMassChain(40, 17);
  c.problem.initial_a.resize(0, 0);
  const FactorizeReport r = Factorize(c.problem, FactorizeOptions{});
  ASSERT_EQ(r.status, SolveStatus::kConverged) << r.message;
  EXPECT_TRUE(r.fill_pivoted);
  EXPECT_EQ(r.jacobian_rank, r.jacobian_cols);
  EXPECT_LT((r.a - c.true_a).cwiseAbs().maxCoeff(), 1e-8);
  EXPECT_LT(r.assigned_element_error, 1e-8);
  // Small, well-conditioned cases keep Figure 23's order exactly.
  KnownMassChain small = RandomMassChain(8, 5);
  EXPECT_FALSE(Factorize(small.problem, FactorizeOptions{}).fill_pivoted);
}

TEST(DualDomain, LevenbergMarquardtConvergesFromTheNominalStartWhereTheLineSearchStalls) {
  // From the nominal design at N = 50 the Armijo-backtracked Newton step stalls at a local
  // minimum of |h| (residual ~6e-3); Levenberg-Marquardt takes over and reaches the root.
  KnownMassChain c = RandomMassChain(50, 17);
  FactorizeOptions plain;
  plain.levenberg_marquardt = false;
  const FactorizeReport stalled = Factorize(c.problem, plain);
  EXPECT_EQ(stalled.status, SolveStatus::kDiverged) << stalled.message;
  EXPECT_EQ(stalled.lm_steps, 0);

  const FactorizeReport r = Factorize(c.problem, FactorizeOptions{});
  ASSERT_EQ(r.status, SolveStatus::kConverged) << r.message;
  EXPECT_GT(r.lm_steps, 0);
  EXPECT_GE(r.switches_to_lm, 1);
  EXPECT_EQ(r.newton_steps + r.lm_steps, static_cast<int>(r.iterations.size()));
  int lm_marked = 0;
  for (const auto& it : r.iterations) lm_marked += it.levenberg_marquardt ? 1 : 0;
  EXPECT_EQ(lm_marked, r.lm_steps);
  EXPECT_LT(r.residual, 1e-9);
  // Independent check: Eigen's eigen-decomposition of the returned A~.
  EXPECT_LT(r.eigenvalue_error, 1e-9);
  EXPECT_LT(r.assigned_element_error, 1e-8);
  EXPECT_GT(r.target_match.minCoeff(), 0.9999);
  // The root reached from this start is not A~(p_true) (max entry difference ~7e-3; the
  // unassigned elements differ, every specified quantity holds), so besides the eigen-
  // decomposition the check is that A~ lies in the structure.
  const AffineStructure& st = c.problem.structure;
  Eigen::VectorXd a_free(static_cast<Eigen::Index>(st.free.size()));
  std::vector<char> is_free(static_cast<std::size_t>(50 * 50), 0);
  for (std::size_t f = 0; f < st.free.size(); ++f) {
    a_free(static_cast<Eigen::Index>(f)) = r.a(st.free[f] / 50, st.free[f] % 50);
    is_free[static_cast<std::size_t>(st.free[f])] = 1;
  }
  for (int e = 0; e < 50 * 50; ++e) {
    if (!is_free[static_cast<std::size_t>(e)]) {
      EXPECT_EQ(r.a(e / 50, e % 50), st.values(e / 50, e % 50)) << e;
    }
  }
  if (st.equality.rows() > 0) {
    EXPECT_LT((st.equality * a_free - st.rhs).cwiseAbs().maxCoeff(), 1e-9);
  }
}

}  // namespace
}  // namespace modeshaper::assign
