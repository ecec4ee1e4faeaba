// The polish (optimize.cc): Levenberg-Marquardt steps that keep the box and the constraints'
// linearisations, with second-order corrections for curved constraints. Problems with known
// optima: a quadratic objective with active box bounds and linear rows, and a curved active
// constraint that a step without the constraints' linearisation cannot follow.
#include <cmath>
#include <limits>
#include <utility>

#include <gtest/gtest.h>

#include "optimize/study.h"
#include "optimize_fixtures.h"

namespace modeshaper::optimize {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// f = |x - a|^2 / 2 (a Gauss-Newton Nlp with H = I), box [lo, hi], and rows c(x) <= c_U.
class QuadraticNlp : public testing::BoundedNlp {
 public:
  QuadraticNlp(Eigen::VectorXd a, Eigen::VectorXd lo, Eigen::VectorXd hi, const Eigen::VectorXd& c_upper)
      : BoundedNlp(std::move(lo), std::move(hi), Eigen::VectorXd::Constant(c_upper.size(), -kInf), c_upper), a_(std::move(a)) {}
  bool gauss_newton() const override { return true; }
  bool Evaluate(const Eigen::VectorXd& x, bool derivatives, NlpPoint* out) const override {
    out->f = 0.5 * (x - a_).squaredNorm();
    Rows(x, &out->c, derivatives ? &out->jac : nullptr);
    if (derivatives) {
      out->grad = x - a_;
      out->hessian = Eigen::MatrixXd::Identity(x.size(), x.size());
    }
    return true;
  }

 protected:
  virtual void Rows(const Eigen::VectorXd& x, Eigen::VectorXd* c, Eigen::MatrixXd* jac) const = 0;

 private:
  Eigen::VectorXd a_;
};

// Rows x_1 + x_2 <= 1.5 and x_3 >= -5 written as -x_3 <= 5 (never active).
class LinearRows : public QuadraticNlp {
 public:
  explicit LinearRows(const Eigen::Vector3d& a)
      : QuadraticNlp(a, Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(1), Eigen::Vector2d(1.5, 5)) {}

 protected:
  void Rows(const Eigen::VectorXd& x, Eigen::VectorXd* c, Eigen::MatrixXd* jac) const override {
    c->resize(2);
    *c << x(0) + x(1), -x(2);
    if (jac) {
      jac->setZero(2, 3);
      (*jac)(0, 0) = (*jac)(0, 1) = 1;
      (*jac)(1, 2) = -1;
    }
  }
};

// The unit disk |x|^2 <= 1 in the box [-3, 3]^2.
class Disk : public QuadraticNlp {
 public:
  explicit Disk(const Eigen::Vector2d& a)
      : QuadraticNlp(a, Eigen::Vector2d::Constant(-3), Eigen::Vector2d::Constant(3), Eigen::VectorXd::Ones(1)) {}

 protected:
  void Rows(const Eigen::VectorXd& x, Eigen::VectorXd* c, Eigen::MatrixXd* jac) const override {
    c->resize(1);
    (*c)(0) = x.squaredNorm();
    if (jac) *jac = 2 * x.transpose();
  }
};

SolverResult PolishFrom(const Nlp& nlp, const Eigen::VectorXd& x) {
  SolverResult r;
  r.x = x;
  NlpPoint p;
  nlp.Evaluate(x, false, &p);
  r.f = p.f;
  r.violation = Violation(nlp, x, p.c);
  internal::Polish(nlp, 30, JobContext(), &r);
  return r;
}

// min |x - (2, 2, -3)|^2 / 2: x_3 stops at its bound -1, x_1 + x_2 at 1.5 (0.75 each, inside
// the box). From the origin, where nothing is active.
TEST(Polish, ReachesTheOptimumOnActiveBoundsAndALinearRow) {
  const LinearRows nlp(Eigen::Vector3d(2, 2, -3));
  const SolverResult r = PolishFrom(nlp, Eigen::Vector3d::Zero());
  EXPECT_GT(r.polish_steps, 0);
  EXPECT_NEAR(r.x(0), 0.75, 1e-9);
  EXPECT_NEAR(r.x(1), 0.75, 1e-9);
  EXPECT_EQ(r.x(2), -1);  // held at the bound exactly
  EXPECT_LE(r.violation, 1e-14);
}

// min |x - (0, 2, 0)|^2 / 2 from (0.75, 0.75, 0), on the row x_1 + x_2 = 1.5: the optimum
// (0, 1, 0) leaves the row (its multiplier turns negative once x_2 reaches its bound).
TEST(Polish, LeavesARowWhoseMultiplierTurnsNegative) {
  const LinearRows nlp(Eigen::Vector3d(0, 2, 0));
  const SolverResult r = PolishFrom(nlp, Eigen::Vector3d(0.75, 0.75, 0));
  EXPECT_NEAR(r.x(0), 0, 1e-9);
  EXPECT_EQ(r.x(1), 1);
  EXPECT_NEAR(r.x(2), 0, 1e-9);
  EXPECT_LE(r.violation, 1e-14);
}

// min |x - a|^2 / 2 on the unit disk for a = (2, 1) outside it, from a point on the circle
// where every descent step without the disk's linearisation leaves the disk: the optimum
// a / |a| is reached along the circle, the violation kept within the polish's slack.
TEST(Polish, FollowsACurvedActiveConstraintToTheOptimum) {
  const Eigen::Vector2d a(2, 1);
  const Disk nlp(a);
  const Eigen::Vector2d start(std::cos(-0.2), std::sin(-0.2));
  ASSERT_GT(a.dot(start), 1);  // -grad f = a - x points out of the disk here
  const SolverResult r = PolishFrom(nlp, start);
  EXPECT_GT(r.polish_steps, 0);
  EXPECT_LT((r.x - a.normalized()).norm(), 1e-7);
  EXPECT_LE(r.violation, 1e-14);
  EXPECT_NEAR(r.f, 0.5 * std::pow(a.norm() - 1, 2), 1e-12);
}

// On the ch. VI strict tight pendulum, a pattern search stopped at a coarse mesh leaves designs
// near the best one with the eigenvalue constraint active; the polish takes them to the design
// Ipopt finds from the same start (to 1e-9 in J) with phi met. (Before the constraints'
// linearisation the polish stopped at the constraint: these designs stayed 0.02-0.6 % above.)
TEST(Polish, FinishesCoarsePatternSearchDesignsOnTheActiveEigenvalueConstraint) {
  OptimizeSpec s = testing::Read(testing::PendulumSpec("[1,2]", "tight", "strict", "\"pattern_search\""));
  s.solver.pattern.mesh_tolerance = 3e-3;
  s.solver.pattern.stall_iterations = 30;
  s.solver.pattern.stall_tolerance = 1e-3;
  const internal::DesignNlp nlp(s.problem, "/spec");
  auto pattern = MakeBackend(BackendKind::kPatternSearch);
  auto ipopt = MakeBackend(BackendKind::kIpopt);
  SolverOptions ipopt_options;
  int gaps = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const Eigen::VectorXd start = RandomStart(s.problem, 1, trial);
    const TrialResult reference = internal::Solve(nlp, *ipopt, ipopt_options, start, JobContext());
    SolverOptions unpolished = s.solver;
    unpolished.polish_iterations = 0;
    const TrialResult coarse = internal::Solve(nlp, *pattern, unpolished, start, JobContext());
    const double j = reference.figures.j_comp;
    // The starts whose coarse design is in the reference's basin (within 1 %) but short of it.
    if (reference.status != SolveStatus::kConverged || !(coarse.figures.j_comp > j * (1 + 1e-4)) ||
        !(coarse.figures.j_comp < j * 1.01))
      continue;
    ++gaps;
    const TrialResult polished = internal::Solve(nlp, *pattern, s.solver, start, JobContext());
    EXPECT_NEAR(polished.figures.j_comp, j, 1e-9 * j) << "trial " << trial << ", unpolished " << coarse.figures.j_comp << ", polish steps " << polished.solve.polish_steps;
    EXPECT_TRUE(polished.figures.phi_met) << trial;
    EXPECT_LE(polished.solve.violation, 1e-14) << trial;
  }
  EXPECT_GE(gaps, 3);
}

// Pattern search's unset stops: the hand-over ones when the polish follows (Frobenius norm,
// polish on), the final (MATLAB's mesh, our stall rule) ones otherwise; a set value either way.
TEST(Polish, PatternSearchHandsOverToThePolishOnlyWhenOneFollows) {
  using P = PatternSearchOptions;
  OptimizeSpec s = testing::Read(testing::PendulumSpec("[1,2]", "tight", "strict", "\"pattern_search\""));
  const internal::DesignNlp frobenius(s.problem, "/spec");
  SolverOptions r = internal::ResolvedOptions(frobenius, s.solver);
  EXPECT_EQ(r.pattern.mesh_tolerance, P::kHandOverMeshTolerance);
  EXPECT_EQ(r.pattern.stall_iterations, P::kHandOverStallIterations);
  EXPECT_EQ(r.pattern.stall_tolerance, P::kHandOverStallTolerance);
  SolverOptions no_polish = s.solver;
  no_polish.polish_iterations = 0;
  r = internal::ResolvedOptions(frobenius, no_polish);
  EXPECT_EQ(r.pattern.mesh_tolerance, P::kFinalMeshTolerance);
  EXPECT_EQ(r.pattern.stall_iterations, P::kFinalStallIterations);
  EXPECT_EQ(r.pattern.stall_tolerance, P::kFinalStallTolerance);
  s.problem.norm = Norm::kOne;  // no Gauss-Newton form: no polish
  const internal::DesignNlp one(s.problem, "/spec");
  EXPECT_EQ(internal::ResolvedOptions(one, s.solver).pattern.mesh_tolerance, P::kFinalMeshTolerance);
  SolverOptions set = s.solver;
  set.pattern.mesh_tolerance = 1e-5;
  set.pattern.stall_iterations = 0;
  r = internal::ResolvedOptions(frobenius, set);
  EXPECT_EQ(r.pattern.mesh_tolerance, 1e-5);
  EXPECT_EQ(r.pattern.stall_iterations, 0);
  EXPECT_EQ(r.pattern.stall_tolerance, P::kHandOverStallTolerance);
}

}  // namespace
}  // namespace modeshaper::optimize
