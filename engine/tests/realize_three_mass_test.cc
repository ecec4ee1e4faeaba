// realize on the chapter V factorization: positive m, k, c and the twelve gains of app. E.
#include <gtest/gtest.h>

#include "modeshaper/assign/case_studies.h"
#include "modeshaper/realize/realize.h"

namespace modeshaper::realize {
namespace {

RealizeProblem Problem(const assign::ThreeMassCase& c, const Eigen::MatrixXd& target) {
  RealizeProblem p;
  p.model = c.model.model.get();
  p.base = c.model.parameters;
  const int np = p.model->parameter_count();
  p.lower = Eigen::VectorXd::Constant(np, -std::numeric_limits<double>::infinity());
  p.upper = Eigen::VectorXd::Constant(np, std::numeric_limits<double>::infinity());
  p.lower.head(3).setConstant(0.1);   // masses 0.1 .. 1 kg
  p.upper.head(3).setConstant(1.0);
  p.lower.segment(3, 6).setConstant(1e-3);  // springs and dampers > 0
  p.target = target;
  return p;
}

TEST(Realize, ReproducesTheFactorizedMatrixWithPositiveParameters) {
  const assign::ThreeMassCase c = assign::ChapterFiveThreeMass();
  const assign::FactorizeReport f = assign::Factorize(c.problem, assign::FactorizeOptions{});
  ASSERT_EQ(f.status, SolveStatus::kConverged);
  const RealizeReport r = Realize(Problem(c, f.a), RealizeOptions{});
  ASSERT_EQ(r.status, SolveStatus::kConverged) << r.message << " " << r.ipopt_status;
  EXPECT_LE((c.model.model->ClosedLoop(r.parameters) - f.a).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(r.parameters.size(), 9 + 12);
  for (int i = 0; i < 9; ++i) EXPECT_GT(r.parameters(i), 0.0) << c.model.model->parameters()[i].name;
  std::cout << "realized " << r.parameters.transpose() << "\nresidual " << r.residual << " effort " << r.gain_effort << "\n";
}

TEST(Realize, ReportsTheClosestDesignWhenNoPositiveOneExists) {
  const assign::ThreeMassCase c = assign::ChapterFiveThreeMass();
  Eigen::MatrixXd target = c.model.model->ClosedLoop(c.model.parameters);
  target(1, 0) = -0.5;  // c2 / m2 < 0: a negative damper between masses 1 and 2
  target(1, 1) = 0.5 - target(1, 2);
  const RealizeReport r = Realize(Problem(c, target), RealizeOptions{});
  EXPECT_EQ(r.status, SolveStatus::kInfeasible);
  EXPECT_GT(r.residual, 1e-3);
  EXPECT_TRUE(r.parameters.allFinite());
  const int c2 = c.model.model->IndexOf("c2");
  bool c2_active = false;
  for (const auto& a : r.active) c2_active |= a.parameter == c2 && !a.upper;
  EXPECT_TRUE(c2_active);
}

}  // namespace
}  // namespace modeshaper::realize
