// Strict and relaxed formulations: exact first derivatives against central differences.
#include <gtest/gtest.h>

#include <random>

#include "optimize/formulation.h"
#include "optimize/residual.h"
#include "optimize_fixtures.h"

namespace modeshaper::optimize {
namespace {

using testing::PendulumSpec;
using testing::Read;

// Central differences of f and c along each variable, relative to the point's scale.
void ExpectDerivativesMatch(const internal::DesignNlp& nlp, const Eigen::VectorXd& x, double tol) {
  NlpPoint p;
  ASSERT_TRUE(nlp.Evaluate(x, true, &p));
  for (int i = 0; i < nlp.variables(); ++i) {
    // Two step sizes, relative to the variable's magnitude: inertia's tight range is only
    // 0.001 wide, and f ~ 500 makes round-off dominate a step scaled to that width.
    double f_err = 1e300;
    Eigen::VectorXd c_err = Eigen::VectorXd::Constant(nlp.constraints(), 1e300);
    for (double rel : {1e-5, 1e-6}) {
      const double h = rel * std::max(nlp.scale()(i), std::abs(x(i)));
      Eigen::VectorXd xp = x, xm = x;
      xp(i) += h;
      xm(i) -= h;
      NlpPoint a, b;
      ASSERT_TRUE(nlp.Evaluate(xp, false, &a));
      ASSERT_TRUE(nlp.Evaluate(xm, false, &b));
      const double fd = (a.f - b.f) / (2 * h);
      f_err = std::min(f_err, std::abs(p.grad(i) - fd) / std::max(1.0, std::abs(fd)));
      for (int k = 0; k < nlp.constraints(); ++k) {
        const double cd = (a.c(k) - b.c(k)) / (2 * h);
        c_err(k) = std::min(c_err(k), std::abs(p.jac(k, i) - cd) / std::max(1.0, std::abs(cd)));
      }
    }
    EXPECT_LT(f_err, tol) << "df/dx" << i;
    for (int k = 0; k < nlp.constraints(); ++k) EXPECT_LT(c_err(k), tol) << "dc" << k << "/dx" << i;
  }
}

class FormulationGradients : public ::testing::TestWithParam<std::tuple<std::string, std::string, std::string>> {};

TEST_P(FormulationGradients, MatchCentralDifferences) {
  const auto& [formulation, norm, actuated] = GetParam();
  Json spec = PendulumSpec(actuated, "tight", formulation);
  spec["norm"] = norm;
  OptimizeSpec s = Read(spec);
  internal::DesignNlp nlp(s.problem, "/spec");
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::VectorXd x = nlp.FromParameters(RandomStart(s.problem, 7, trial));
    ExpectDerivativesMatch(nlp, x, 2e-5);
  }
}

INSTANTIATE_TEST_SUITE_P(Pendulum, FormulationGradients,
                         ::testing::Combine(::testing::Values("strict", "relaxed"), ::testing::Values("frobenius", "two"),
                                            ::testing::Values("[1,2]", "[1,2,3]")));

// A~ affine in the entries makes f = |R|^2 / 2 quadratic: the Gauss-Newton Hessian is exact
// and must match central differences of the exact gradient.
TEST(StrictFormulation, GaussNewtonHessianIsExactForAnAffineModel) {
  OptimizeSpec s = Read(Json::parse(R"({"model": {"type": "affine", "a0": {"rows": 2, "cols": 2, "data": [0, 1, 0, 0]},
      "free": [[2, 1], [2, 2]]}, "targets": [{"eigenvalue": [-0.5, 2], "eigenvector": [[1, 0], [-0.5, 2]]}],
      "phi": -1, "bounds": {"groups": {"entry": [-10, 10]}}})"));
  internal::DesignNlp nlp(s.problem, "/spec");
  ASSERT_TRUE(nlp.gauss_newton());
  const Eigen::VectorXd x = nlp.FromParameters(RandomStart(s.problem, 3, 0));
  NlpPoint p;
  ASSERT_TRUE(nlp.Evaluate(x, true, &p));
  ASSERT_EQ(p.hessian.rows(), nlp.variables());
  for (int i = 0; i < nlp.variables(); ++i) {
    Eigen::VectorXd xp = x, xm = x;
    xp(i) += 1e-5;
    xm(i) -= 1e-5;
    NlpPoint a, b;
    ASSERT_TRUE(nlp.Evaluate(xp, true, &a));
    ASSERT_TRUE(nlp.Evaluate(xm, true, &b));
    const Eigen::VectorXd col = (a.grad - b.grad) / 2e-5;
    EXPECT_LT((col - p.hessian.col(i)).norm(), 1e-6 * std::max(1.0, col.norm())) << i;
  }
}

TEST(StrictFormulation, ObjectiveAloneMatchesEvaluate) {
  OptimizeSpec s = Read(PendulumSpec());
  internal::DesignNlp nlp(s.problem, "/spec");
  const Eigen::VectorXd x = nlp.FromParameters(RandomStart(s.problem, 4, 0));
  NlpPoint p;
  double f = 0;
  ASSERT_TRUE(nlp.Evaluate(x, false, &p));
  ASSERT_TRUE(nlp.EvaluateObjective(x, &f));
  EXPECT_DOUBLE_EQ(f, p.f);
}

// The last derivative evaluation is reused at the same x (the polish starts from the point a
// gradient backend stopped at): the same point as a fresh evaluation, never another Nlp's.
TEST(StrictFormulation, ReusedDerivativePointEqualsAFreshEvaluation) {
  OptimizeSpec s = Read(PendulumSpec());
  internal::DesignNlp nlp(s.problem, "/spec");
  const Eigen::VectorXd x = nlp.FromParameters(RandomStart(s.problem, 2, 0));
  const Eigen::VectorXd y = nlp.FromParameters(RandomStart(s.problem, 2, 1));
  NlpPoint fresh, other, again, reused;
  ASSERT_TRUE(nlp.Evaluate(x, true, &fresh));
  EXPECT_TRUE(nlp.HasDerivativePoint(x));
  ASSERT_TRUE(nlp.Evaluate(y, true, &other));
  EXPECT_FALSE(nlp.HasDerivativePoint(x));
  EXPECT_NE(other.f, fresh.f);
  ASSERT_TRUE(nlp.Evaluate(x, true, &again));  // evaluated anew
  ASSERT_TRUE(nlp.HasDerivativePoint(x));
  ASSERT_TRUE(nlp.Evaluate(x, true, &reused));  // from the cache
  for (const NlpPoint* q : {&again, &reused}) {
    EXPECT_EQ(q->f, fresh.f);
    EXPECT_EQ(q->c, fresh.c);
    EXPECT_EQ(q->grad, fresh.grad);
    EXPECT_EQ(q->jac, fresh.jac);
    EXPECT_EQ(q->hessian, fresh.hessian);
  }
  const internal::DesignNlp twin(s.problem, "/spec");  // same problem, another Nlp
  EXPECT_FALSE(twin.HasDerivativePoint(x));
}

// The fixed-size orders (2, 4, 6, 8) give the dynamic solver's eigenvalues bit for bit (the
// strict evaluation's constraint values, so every pattern-search trial, must not change), and
// one solver reused across orders keeps each order's values apart.
TEST(EigenvalueSolver, EqualsTheDynamicSolverBitForBit) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 3.0);
  internal::EigenvalueSolver solver;
  for (int n : {1, 2, 3, 4, 5, 6, 8, 10}) {
    for (int trial = 0; trial < 200; ++trial) {
      // The pendulum's closed-loop shape (accelerations over [velocities; positions]) and, every
      // other trial, a dense matrix.
      Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
      const int half = n / 2;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          if (trial % 2 == 1 || i < half || n % 2 == 1) a(i, j) = normal(rng);
      if (trial % 2 == 0 && n % 2 == 0) a.bottomLeftCorner(half, half).setIdentity();
      const Eigen::EigenSolver<Eigen::MatrixXd> reference(a, false);
      ASSERT_EQ(reference.info(), Eigen::Success);
      ASSERT_TRUE(solver.Compute(a)) << n;
      ASSERT_EQ(solver.values().size(), n);
      for (int k = 0; k < n; ++k) {
        EXPECT_EQ(solver.values()(k).real(), reference.eigenvalues()(k).real()) << "n " << n << " trial " << trial;
        EXPECT_EQ(solver.values()(k).imag(), reference.eigenvalues()(k).imag()) << "n " << n << " trial " << trial;
      }
    }
  }
}

TEST(EigenvalueSolver, ReportsANonFiniteMatrix) {
  internal::EigenvalueSolver solver;
  Eigen::MatrixXd a = Eigen::MatrixXd::Identity(6, 6);
  a(3, 2) = std::numeric_limits<double>::quiet_NaN();  // below the diagonal: the QR iteration sees it
  EXPECT_FALSE(solver.Compute(a) && solver.values().allFinite());
}

TEST(StrictFormulation, HasOneConstraintPerUnspecifiedEigenvalue) {
  OptimizeSpec s = Read(PendulumSpec());
  internal::DesignNlp nlp(s.problem, "/spec");
  EXPECT_EQ(nlp.variables(), 12 + 12);  // M, l, I, k per link + a 2 x 6 gain matrix
  EXPECT_EQ(nlp.constraints(), 4);
  NlpPoint p;
  const Eigen::VectorXd x = nlp.FromParameters(RandomStart(s.problem, 1, 0));
  ASSERT_TRUE(nlp.Evaluate(x, false, &p));
  for (int k = 1; k < 4; ++k) EXPECT_GE(p.c(k - 1), p.c(k));  // descending real parts
}

TEST(RelaxedFormulation, StartsItsFreeEigenstatesFromTheModel) {
  OptimizeSpec s = Read(PendulumSpec("[1,2]", "tight", "relaxed"));
  internal::DesignNlp nlp(s.problem, "/spec");
  EXPECT_EQ(nlp.variables(), 24 + 4 * (1 + 6));
  EXPECT_EQ(nlp.constraints(), 0);
  const Eigen::VectorXd x = nlp.FromParameters(RandomStart(s.problem, 1, 0));
  for (int k = 0; k < 4; ++k) EXPECT_LE(x(24 + k), -0.4);
  EXPECT_TRUE(((x.array() >= nlp.lower().array()) && (x.array() <= nlp.upper().array())).all());
}

Json IndependentRelaxedSpec(const std::string& actuated, double eps) {
  Json spec = PendulumSpec(actuated, "tight", "relaxed");
  spec["relaxed"] = {{"independence", eps}};
  return spec;
}

TEST(RelaxedFormulation, IndependenceConstraintDerivativesMatchCentralDifferences) {
  for (const std::string actuated : {"[1,2]", "[1,2,3]"}) {
    OptimizeSpec s = Read(IndependentRelaxedSpec(actuated, 0.01));
    internal::DesignNlp nlp(s.problem, "/spec");
    ASSERT_EQ(nlp.constraints(), 1);
    ASSERT_EQ(nlp.independence_row(), 0);
    for (int trial = 0; trial < 3; ++trial) {
      const Eigen::VectorXd x = nlp.FromParameters(RandomStart(s.problem, 7, trial));
      NlpPoint p;
      ASSERT_TRUE(nlp.Evaluate(x, false, &p));
      EXPECT_LE(p.c(0), 1e-12);  // Hadamard: det of a unit-diagonal Gram <= 1
      EXPECT_GT(p.c(0), -50.0) << "a complex pair starts from Re v and Im v, not Re v twice";
      ExpectDerivativesMatch(nlp, x, 2e-5);
    }
  }
}

TEST(RelaxedFormulation, IndependenceConstraintRejectsDuplicatedFreeColumns) {
  OptimizeSpec s = Read(IndependentRelaxedSpec("[1,2]", 0.01));
  internal::DesignNlp nlp(s.problem, "/spec");
  const int ny = nlp.variables() - 4 * (1 + 6);
  const Eigen::VectorXd x = nlp.FromParameters(RandomStart(s.problem, 1, 0));
  NlpPoint p;
  ASSERT_TRUE(nlp.Evaluate(x, false, &p));
  ASSERT_GE(p.c(0), nlp.constraint_lower()(0));  // a feasible start
  // Free column 2 collapsed onto free column 1 (the same lambda too): the degenerate relaxed
  // solution, in which both residual columns can vanish together.
  Eigen::VectorXd dup = x;
  dup(ny + 1) = dup(ny);
  dup.segment(ny + 4 + 6, 6) = dup.segment(ny + 4, 6);
  ASSERT_TRUE(nlp.Evaluate(dup, false, &p));
  EXPECT_LT(p.c(0), -100.0);
  // Nearly collapsed: still far below log(0.01), i.e. infeasible, and the derivatives exist.
  dup(ny + 4 + 6) += 1e-3;
  ASSERT_TRUE(nlp.Evaluate(dup, true, &p));
  EXPECT_LT(p.c(0), std::log(0.01) - 5);
  EXPECT_GT(p.jac.row(0).norm(), 0);
  // Off (the thesis' eq. 92): no constraint, the duplicate is admissible.
  OptimizeSpec off = Read(PendulumSpec("[1,2]", "tight", "relaxed"));
  internal::DesignNlp nlp_off(off.problem, "/spec");
  EXPECT_EQ(nlp_off.constraints(), 0);
  EXPECT_EQ(nlp_off.independence_row(), -1);
}

TEST(DesignMap, EliminatesAffineEqualities) {
  // a21 + a22 = -5 ties the two free entries: one reduced variable, one linear constraint.
  Json spec = Json::parse(R"({"model": {"type": "affine", "a0": {"rows": 2, "cols": 2, "data": [0, 1, 0, 0]},
      "free": [[2, 1], [2, 2]], "equalities": [{"terms": [[2, 1, 1], [2, 2, 1]], "rhs": -5}]},
      "targets": [{"eigenvalue": [-1, 0], "eigenvector": [[1, 0], [-1, 0]]}], "phi": -2,
      "bounds": {"groups": {"entry": [-10, 10]}}})");
  OptimizeSpec s = Read(spec);
  internal::DesignNlp nlp(s.problem, "/spec");
  EXPECT_EQ(nlp.variables(), 1);
  EXPECT_EQ(nlp.constraints(), 1 + 1);
  const Eigen::VectorXd full = nlp.ToParameters(Eigen::VectorXd::Constant(1, 3.0));
  EXPECT_NEAR(full.sum(), -5, 1e-12);
  ExpectDerivativesMatch(nlp, Eigen::VectorXd::Constant(1, -1.5), 1e-5);
}

}  // namespace
}  // namespace modeshaper::optimize
