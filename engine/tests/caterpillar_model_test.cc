// The extensible-link model pieces: kinematics, the equilibrium matrix, LSI, differentiation.
#include <cmath>

#include <gtest/gtest.h>

#include "caterpillar/differentiate.h"
#include "caterpillar/lsi.h"
#include "modeshaper/caterpillar/inverse_dynamics.h"
#include "modeshaper/caterpillar/inverse_kinematics.h"
#include "modeshaper/caterpillar/model.h"

namespace modeshaper::caterpillar {
namespace {

Eigen::VectorXd BentConfiguration(const CaterpillarModel& m) {
  Eigen::VectorXd z(m.ConfigurationSize());
  z(0) = 0.01;
  z(1) = 0.004;
  for (int k = 1; k <= m.LinkCount(); ++k) {
    z(2 * k) = m.links[static_cast<std::size_t>(k - 1)].length * (1 + 0.1 * std::sin(k));
    z(2 * k + 1) = 0.3 * std::cos(0.7 * k);
  }
  return z;
}

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

TEST(CaterpillarModel, HasTheThesisSizesAndBodyWeight) {
  const CaterpillarModel m = ManducaModel();
  EXPECT_EQ(m.ConfigurationSize(), 26);
  EXPECT_EQ(m.UnknownCount(), 60);
  EXPECT_EQ(m.markers.size(), 13u);
  EXPECT_NEAR(m.BodyWeight(), 0.0416, 1e-4);  // Figure 11 caption
}

TEST(CaterpillarModel, MarkerJacobianMatchesFiniteDifferences) {
  const CaterpillarModel m = ManducaModel();
  const Eigen::VectorXd z = BentConfiguration(m);
  const Eigen::MatrixXd j = MarkerJacobian(m, z);
  for (Eigen::Index i = 0; i < z.size(); ++i) {
    Eigen::VectorXd a = z, b = z;
    a(i) += 1e-7;
    b(i) -= 1e-7;
    const Eigen::VectorXd fd = (MarkerPositions(m, a) - MarkerPositions(m, b)) / 2e-7;
    EXPECT_LT((fd - j.col(i)).cwiseAbs().maxCoeff(), 1e-7) << "variable " << i;
  }
  EXPECT_EQ(MarkerRank(m, z), 26);
}

TEST(CaterpillarModel, ConfigurationRoundTripsThroughJointPositions) {
  const CaterpillarModel m = ManducaModel();
  const Eigen::VectorXd z = BentConfiguration(m);
  EXPECT_LT((ConfigurationFromJoints(PoseOf(m, z).joints) - z).cwiseAbs().maxCoeff(), 1e-14);
}

// eq. (8): markers of a chain partly below the ground. Unconstrained least squares reproduces the
// sunken chain exactly; with the constraint every joint stays at y >= ground_height.
TEST(CaterpillarInverseKinematics, KeepsEveryJointAboveTheGround) {
  const CaterpillarModel m = ManducaModel();
  Eigen::Matrix2Xd joints(2, m.LinkCount() + 1);
  double x = 0;
  for (int k = 0; k <= m.LinkCount(); ++k) {
    joints.col(k) << x, -5e-4 + 4e-4 * std::sin(1.3 * k);
    if (k < m.LinkCount()) x += m.links[static_cast<std::size_t>(k)].length;
  }
  const Eigen::VectorXd truth = ConfigurationFromJoints(joints);
  const Eigen::VectorXd markers = MarkerPositions(m, truth);
  IkOptions free_options;
  free_options.ground_constraint = false;
  const IkFrame free = SolveFrame(m, markers, InitialGuess(m, markers), free_options);
  ASSERT_EQ(free.status, SolveStatus::kConverged);
  EXPECT_LT((PoseOf(m, free.z).joints - joints).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(PoseOf(m, free.z).joints.row(1).minCoeff(), -5e-4);
  const IkFrame held = SolveFrame(m, markers, InitialGuess(m, markers), IkOptions{});
  ASSERT_EQ(held.status, SolveStatus::kConverged);
  EXPECT_GE(PoseOf(m, held.z).joints.row(1).minCoeff(), m.ground_height - 1e-12);
  EXPECT_GT(held.active_ground, 0);
  EXPECT_GT(held.rms_residual, free.rms_residual);  // the constraint costs marker fit
}

// Independent Newton-Euler: forces and moments about each centre from explicit application points.
TEST(CaterpillarModel, EquilibriumMatrixMatchesExplicitNewtonEuler) {
  const CaterpillarModel m = ManducaModel();
  const Pose pose = PoseOf(m, BentConfiguration(m));
  const int n = m.LinkCount();
  const UnknownLayout lay{n};
  const Eigen::VectorXd u = Eigen::VectorXd::Random(lay.Size());
  const Eigen::VectorXd au = EquilibriumMatrix(m, pose) * u;
  auto reaction = [&](int joint) { return Eigen::Vector2d(u.segment<2>(lay.Reaction(joint))); };
  auto offset = [&](int joint) {
    for (const Proleg& p : m.prolegs) {
      if (p.joint == joint) return p.offset;
    }
    return 0.0;
  };
  for (int k = 1; k <= n; ++k) {
    const Eigen::Vector2d c = pose.centres.col(k - 1), back = pose.joints.col(k - 1), front = pose.joints.col(k);
    const Eigen::Vector2d perp = PerpUnit(pose.angles(k - 1));
    Eigen::Vector2d force = -u.segment<2>(lay.Force(k));
    double moment = -u(lay.Torque(k)) + Cross(front - c, -u.segment<2>(lay.Force(k)));
    if (k > 1) {
      force += u.segment<2>(lay.Force(k - 1));
      moment += u(lay.Torque(k - 1)) + Cross(back - c, u.segment<2>(lay.Force(k - 1)));
    }
    force += reaction(k - 1);
    moment += Cross(back + offset(k - 1) * perp - c, reaction(k - 1));
    if (k < n) {
      force += reaction(k);
      moment += Cross(front + offset(k) * perp - c, reaction(k));
    }
    EXPECT_NEAR(au(3 * (k - 1)), force.x(), 1e-12);
    EXPECT_NEAR(au(3 * (k - 1) + 1), force.y(), 1e-12);
    EXPECT_NEAR(au(3 * (k - 1) + 2), moment, 1e-12);
  }
}

TEST(CaterpillarModel, BoundaryForceIsTheWholeBodyBalance) {
  const CaterpillarModel m = ManducaModel();
  const Eigen::Matrix2Xd zero = Eigen::Matrix2Xd::Zero(2, m.LinkCount());
  const Eigen::Vector2d f = BoundaryForce(m, Eigen::Vector2d(0.01, m.BodyWeight()), zero);
  EXPECT_NEAR(f.x(), 0.01, 1e-15);
  EXPECT_NEAR(f.y(), 0.0, 1e-15);
}

TEST(CaterpillarLsi, MatchesAHandSolvedProblem) {
  // min (x - 2)^2 + (y + 1)^2 s.t. y >= 0, x + y <= 1  ->  (1, 0).
  Eigen::MatrixXd e = Eigen::MatrixXd::Identity(2, 2);
  Eigen::VectorXd f(2);
  f << 2, -1;
  Eigen::MatrixXd g(2, 2);
  g << 0, 1, -1, -1;
  Eigen::VectorXd h(2);
  h << 0, -1;
  const LsiResult r = InequalityLeastSquares(e, f, g, h);
  ASSERT_EQ(r.status, SolveStatus::kConverged);
  EXPECT_NEAR(r.x(0), 1, 1e-12);
  EXPECT_NEAR(r.x(1), 0, 1e-12);
}

TEST(CaterpillarLsi, ReportsInfeasibleConstraints) {
  Eigen::MatrixXd g(2, 1);
  g << 1, -1;
  Eigen::VectorXd h(2);
  h << 1, 0;  // x >= 1 and x <= 0
  const LsiResult r = InequalityLeastSquares(Eigen::MatrixXd::Identity(1, 1), Eigen::VectorXd::Zero(1), g, h);
  EXPECT_EQ(r.status, SolveStatus::kInfeasible);
}

TEST(CaterpillarDifferentiate, RecoversTheSecondDerivativeOfACubicEverywhere) {
  const int frames = 60;
  const double dt = 0.01;
  Eigen::MatrixXd y(frames, 1), truth(frames, 1);
  for (int i = 0; i < frames; ++i) {
    const double t = i * dt;
    y(i, 0) = 1 + 2 * t - 3 * t * t + 4 * t * t * t;
    truth(i, 0) = -6 + 24 * t;
  }
  EXPECT_LT((SmoothedSecondDerivative(y, dt, 11, 3) - truth).cwiseAbs().maxCoeff(), 1e-7);
}

TEST(CaterpillarCorrelation, IsEquationSixteen) {
  Eigen::VectorXd s(3), m(3);
  s << 1, 2, 0;
  m << 2, 4, 0;
  EXPECT_NEAR(TraceCorrelation(s, m), 1.0, 1e-15);
  m << 0, 0, 1;
  EXPECT_NEAR(TraceCorrelation(s, m), 0.0, 1e-15);
  EXPECT_TRUE(std::isnan(TraceCorrelation(s, Eigen::VectorXd::Zero(3))));
}

}  // namespace
}  // namespace modeshaper::caterpillar
