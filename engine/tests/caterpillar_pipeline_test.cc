// Round trips of the chapter II analysis on synthetic crawls with known configurations and forces.
#include <cmath>

#include <gtest/gtest.h>

#include "modeshaper/caterpillar/synthetic.h"
#include "modeshaper/caterpillar/trial.h"

namespace modeshaper::caterpillar {
namespace {

struct RoundTrip {
  Crawl crawl;
  std::vector<IkFrame> ik;
  DynamicsSeries quasi, dynamic;
  double max_joint_error = 0, max_angle_error = 0, rms_joint_error = 0;
};

RoundTrip RunCrawl(double marker_noise, double self_stress = 0) {
  const CaterpillarModel m = ManducaModel();
  CrawlOptions o;
  o.marker_noise = marker_noise;
  o.self_stress = self_stress;
  RoundTrip r;
  r.crawl = GenerateCrawl(m, o, IdOptions{});
  r.ik = SolveTrial(m, r.crawl.trial.markers, IkOptions{});
  for (std::size_t f = 0; f < r.ik.size(); ++f) {
    const Pose est = PoseOf(m, r.ik[f].z), truth = r.crawl.kinematics.poses[f];
    r.max_joint_error = std::max(r.max_joint_error, (est.joints - truth.joints).colwise().norm().maxCoeff());
    r.max_angle_error = std::max(r.max_angle_error, (est.angles - truth.angles).cwiseAbs().maxCoeff());
    r.rms_joint_error += (est.joints - truth.joints).squaredNorm();
  }
  r.rms_joint_error = std::sqrt(r.rms_joint_error / (static_cast<double>(r.ik.size()) * (m.LinkCount() + 1)));
  r.quasi = SolveDynamics(m, r.crawl.trial, KinematicsOf(m, r.crawl.trial, r.ik, SmoothingOptions{}, false), IdOptions{});
  IdOptions dyn;
  dyn.mode = DynamicsMode::kDynamic;
  r.dynamic = SolveDynamics(m, r.crawl.trial, KinematicsOf(m, r.crawl.trial, r.ik, SmoothingOptions{}, true), dyn);
  return r;
}

TEST(CaterpillarRoundTrip, RecoversConfigurationsAndReactionsWithoutNoise) {
  const RoundTrip r = RunCrawl(0.0);
  ASSERT_EQ(r.ik.size(), 354u);
  for (const IkFrame& f : r.ik) ASSERT_EQ(f.status, SolveStatus::kConverged);
  EXPECT_LT(r.max_joint_error, 1e-9);
  for (Eigen::Index p = 0; p < r.quasi.correlation.rows(); ++p) {
    for (int c = 0; c < 2; ++c) {
      EXPECT_GE(r.quasi.correlation(p, c), 0.9) << "proleg " << p << " axis " << c;
      EXPECT_GE(r.dynamic.correlation(p, c), 0.9) << "proleg " << p << " axis " << c;
    }
  }
  // The generator's truth satisfies equilibrium, so the analysis can too.
  EXPECT_LT(r.dynamic.max_residual, 1e-4);
}

TEST(CaterpillarRoundTrip, WarmStartsNeedFewerIterationsThanColdStarts) {
  const CaterpillarModel m = ManducaModel();
  CrawlOptions o;
  o.frames = 60;
  o.marker_noise = 1e-5;
  const Crawl c = GenerateCrawl(m, o, IdOptions{});
  const std::vector<IkFrame> warm = SolveTrial(m, c.trial.markers, IkOptions{});
  int warm_iterations = 0, cold_iterations = 0;
  for (int f = 1; f < c.trial.Frames(); ++f) {
    const Eigen::VectorXd t = c.trial.markers.row(f).transpose();
    const IkFrame cold = SolveFrame(m, t, InitialGuess(m, t), IkOptions{});
    ASSERT_EQ(cold.status, SolveStatus::kConverged) << f;
    ASSERT_EQ(warm[static_cast<std::size_t>(f)].status, SolveStatus::kConverged) << f;
    // Same minimiser either way (the problem is exactly determined and well posed).
    EXPECT_LT((PoseOf(m, cold.z).joints - PoseOf(m, warm[static_cast<std::size_t>(f)].z).joints).cwiseAbs().maxCoeff(), 1e-9) << f;
    warm_iterations += warm[static_cast<std::size_t>(f)].iterations;
    cold_iterations += cold.iterations;
  }
  EXPECT_LT(warm_iterations, cold_iterations);
}

// eq. (13)-(14): every frame's solution meets the thesis' conditions.
TEST(CaterpillarRoundTrip, InverseDynamicsMeetsEveryConditionOfEquationFourteen) {
  const RoundTrip r = RunCrawl(5e-5);
  const CaterpillarModel m = ManducaModel();
  const int n = m.LinkCount();
  const UnknownLayout lay{n};
  const double bw = m.BodyWeight();
  int compression_checks = 0, compression_active = 0;
  for (int f = 0; f < r.crawl.trial.Frames(); ++f) {
    const IdFrame& id = r.quasi.frames[static_cast<std::size_t>(f)];
    ASSERT_EQ(id.status, SolveStatus::kConverged) << f;
    const std::vector<bool>& stance = r.crawl.trial.stance[static_cast<std::size_t>(f)];
    Eigen::Vector2d measured = Eigen::Vector2d::Zero();
    for (std::size_t p = 0; p < m.prolegs.size(); ++p) {
      const Eigen::Vector2d rp = ProlegReaction(m, id.u, static_cast<int>(p));
      if (!stance[p]) EXPECT_EQ(rp.norm(), 0.0) << "swing proleg " << p << " frame " << f;
      else EXPECT_GE(rp.y(), -1e-12 * bw) << "stance proleg " << p << " frame " << f;
      measured += r.crawl.trial.reactions.row(f).segment<2>(2 * static_cast<Eigen::Index>(p)).transpose();
    }
    EXPECT_EQ(id.u(lay.Torque(n)), 0.0) << f;  // T_12 = 0
    const Eigen::Vector2d fn = BoundaryForce(m, measured, Eigen::Matrix2Xd::Zero(2, n));
    EXPECT_EQ((id.u.segment<2>(lay.Force(n)) - fn).norm(), 0.0) << f;  // F_12 from eq. 13
    // Links with no gripping proleg are in axial compression at joints gripped on both sides.
    for (int k = 1; k <= n; ++k) {
      bool supported = false;
      for (std::size_t p = 0; p < m.prolegs.size(); ++p) {
        if ((m.prolegs[p].joint == k - 1 || m.prolegs[p].joint == k) && stance[p]) supported = true;
      }
      if (supported) continue;
      for (int joint : {k - 1, k}) {
        if (joint < 1 || joint >= n) continue;
        bool behind = false, ahead = false;
        for (std::size_t p = 0; p < m.prolegs.size(); ++p) {
          if (!stance[p]) continue;
          behind = behind || m.prolegs[p].joint < joint;
          ahead = ahead || m.prolegs[p].joint > joint;
        }
        if (!(behind && ahead)) continue;
        ++compression_checks;
        // Compression of link k itself: the joint force along link k's axis (the reported
        // `axial` at a joint is resolved on the posterior link, which differs at joint k - 1).
        const double axial = AxialUnit(PoseOf(m, r.ik[static_cast<std::size_t>(f)].z).angles(k - 1))
                                 .dot(id.u.segment<2>(lay.Force(joint)));
        EXPECT_GE(axial, -1e-9 * bw) << "joint " << joint << " frame " << f;
        compression_active += std::abs(axial) < 1e-9 * bw ? 1 : 0;
      }
    }
  }
  EXPECT_GT(compression_checks, 0);
  EXPECT_GT(compression_active, 0);  // the rule binds somewhere, so it is not vacuous
}

TEST(CaterpillarRoundTrip, InverseKinematicsJointErrorIsWithinTwiceTheMarkerNoise) {
  const double sigma = 5e-5;
  const RoundTrip r = RunCrawl(sigma);
  // Joint-position error (2-D) in RMS over all frames and joints, and its worst case.
  EXPECT_LT(r.rms_joint_error, 2 * sigma);
  EXPECT_GT(r.rms_joint_error, 0.5 * sigma);  // noise did reach the configurations
  EXPECT_LT(r.max_joint_error, 6 * sigma);
}

TEST(CaterpillarRoundTrip, VerticalCorrelationDegradesGracefullyWithNoise) {
  double previous = 1.0;
  for (double sigma : {1e-5, 5e-5, 2e-4}) {
    const RoundTrip r = RunCrawl(sigma);
    const double mean_y = r.quasi.correlation.col(1).mean();
    EXPECT_GT(mean_y, 0.8) << "sigma " << sigma;
    EXPECT_LE(mean_y, previous + 1e-3) << "sigma " << sigma;
    previous = mean_y;
  }
}

TEST(CaterpillarRoundTrip, DynamicModeRecoversTheInertialBoundaryForceExactly) {
  const RoundTrip r = RunCrawl(0.0);
  // Dynamic F_n uses smoothed accelerations; with exact kinematics they match the generator's.
  const CaterpillarModel m = ManducaModel();
  const UnknownLayout lay{m.LinkCount()};
  double worst = 0;
  for (std::size_t f = 20; f + 20 < r.ik.size(); ++f) {
    const Eigen::Vector2d truth = r.crawl.forces[f].segment<2>(lay.Force(m.LinkCount()));
    worst = std::max(worst, (r.dynamic.boundary.row(static_cast<Eigen::Index>(f)).head<2>().transpose() - truth).norm());
  }
  EXPECT_LT(worst / m.BodyWeight(), 1e-4);
  EXPECT_GT(r.dynamic.max_inertial_y, 0.0);
  EXPECT_LT(r.dynamic.max_inertial_y, 0.01);  // quasi-static crawling: inertia < 1 % body weight
}

TEST(CaterpillarRoundTrip, SelfStressIsInvisibleToTheAnalysisButVerticalReactionsSurvive) {
  const RoundTrip r = RunCrawl(0.0, 0.5);
  EXPECT_LT(r.quasi.correlation.col(0).minCoeff(), 0.9);  // the tension pair is in the null space
  EXPECT_GE(r.quasi.correlation.col(1).minCoeff(), 0.9);
}

}  // namespace
}  // namespace modeshaper::caterpillar
