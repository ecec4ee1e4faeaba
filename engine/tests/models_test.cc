#include "modeshaper/models/plant_model.h"

#include <random>

#include <gtest/gtest.h>

#include "test_util.h"

namespace modeshaper::models {
namespace {

ModelInstance Make(const Json& j) { return ReadModel(Reader(j, "/spec/model")); }

// Random parameters inside each parameter's limits, around the nominal design.
Eigen::VectorXd RandomParameters(const PlantModel& m, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.6, 1.6), g(-0.5, 0.5);
  Eigen::VectorXd p = m.DefaultParameters();
  for (int i = 0; i < m.parameter_count(); ++i) {
    p(i) = m.parameters()[static_cast<std::size_t>(i)].kind == ParameterKind::kGain ? g(rng) : p(i) * u(rng);
  }
  return p;
}

void ExpectDerivativesMatchFiniteDifferences(const Json& spec) {
  std::mt19937 rng(99);
  ModelInstance mi = Make(spec);
  const PlantModel& m = *mi.model;
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::VectorXd p = RandomParameters(m, rng);
    const Derivatives d = m.Differentiate(p);
    ASSERT_LT((d.a - m.ClosedLoop(p)).norm(), 1e-12 * (1 + d.a.norm()));
    const Eigen::MatrixXd jac = Eigen::MatrixXd(d.jacobian);
    const int n = m.states();
    for (int k = 0; k < m.parameter_count(); ++k) {
      const double h = 1e-4 * std::max(1e-3, std::abs(p(k)));
      Eigen::VectorXd pp = p, pm = p;
      pp(k) += h;
      pm(k) -= h;
      const Eigen::MatrixXd fd = (m.ClosedLoop(pp) - m.ClosedLoop(pm)) / (2 * h);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const double scale = 1e-6 * (1.0 + std::abs(fd(i, j)));
          EXPECT_NEAR(jac(i * n + j, k), fd(i, j), scale)
              << spec["type"] << " d a(" << i << "," << j << ")/d " << m.parameters()[static_cast<std::size_t>(k)].name;
        }
    }
  }
}

TEST(Models, ExactDerivativesMatchFiniteDifferencesForEveryModel) {
  ExpectDerivativesMatchFiniteDifferences({{"type", "cavity_chain"}, {"cavities", 4}, {"pumped", {1, 3}}});
  ExpectDerivativesMatchFiniteDifferences({{"type", "mass_chain"}, {"masses", 3}, {"actuated", {1, 3}}});
  ExpectDerivativesMatchFiniteDifferences({{"type", "pendulum_chain"}, {"links", 3}, {"actuated", {1, 2}}});
  ExpectDerivativesMatchFiniteDifferences(
      {{"type", "pendulum_chain"}, {"links", 4}, {"actuation", "joint"}, {"dampers", true}});
  ExpectDerivativesMatchFiniteDifferences({{"type", "single_pendulum"}});
  ExpectDerivativesMatchFiniteDifferences(
      {{"type", "affine"}, {"a0", {{"rows", 2}, {"cols", 2}, {"data", {0, 1, -2, -3}}}}, {"free", {{2, 1}, {2, 2}}}});
}

TEST(Models, MassChainMatchesAppendixE) {
  ModelInstance mi = Make({{"type", "mass_chain"}, {"masses", 3}, {"actuated", {1, 3}}});
  Eigen::VectorXd p(9 + 12);
  const double m1 = 0.25, m2 = 0.15, m3 = 0.45, k1 = 0.26, k2 = 0.15, k3 = 0.087, c1 = 0.67, c2 = 0.94, c3 = 0.32;
  p.head(9) << m1, m2, m3, k1, k2, k3, c1, c2, c3;
  Eigen::VectorXd k(12);
  for (int i = 0; i < 12; ++i) k(i) = 0.1 * (i + 1) - 0.5;
  p.tail(12) = k;
  const Eigen::MatrixXd a = mi.model->ClosedLoop(p);
  Eigen::MatrixXd e(6, 6);
  e << (-c1 - c2 - k(0)) / m1, (c2 - k(1)) / m1, -k(2) / m1, (-k1 - k2 - k(3)) / m1, (k2 - k(4)) / m1, -k(5) / m1,
      c2 / m2, (-c2 - c3) / m2, c3 / m2, k2 / m2, (-k2 - k3) / m2, k3 / m2,
      -k(6) / m3, (c3 - k(7)) / m3, (-c3 - k(8)) / m3, -k(9) / m3, (k3 - k(10)) / m3, (-k3 - k(11)) / m3,
      1, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0;
  EXPECT_LT((a - e).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(Models, CavityChainMatchesAppendixD) {
  ModelInstance mi = Make({{"type", "cavity_chain"}, {"cavities", 6}});
  Eigen::VectorXd p = mi.parameters;
  const Eigen::MatrixXd a = mi.model->ClosedLoop(p);
  const double pi = 3.14159265358979323846;
  const double r = p(6), len = p(12), eta = p(18), kap = p(0);
  const double alpha = pi * std::pow(r, 4) / (128 * eta * len) + pi * std::pow(r, 3) / (128 * eta * 55.54);
  EXPECT_NEAR(a(0, 0), -alpha * kap, 1e-12 * alpha * kap);
  EXPECT_NEAR(a(0, 1), alpha * kap, 1e-12 * alpha * kap);
  EXPECT_NEAR(a(1, 1), -2 * alpha * kap, 1e-12 * alpha * kap);
  EXPECT_NEAR(a(5, 5), -2 * alpha * kap, 1e-12 * alpha * kap);  // tube 6 vents to ambient
  EXPECT_EQ(a(0, 2), 0.0);
  EXPECT_EQ(mi.model->inputs(), 6);
  EXPECT_EQ(mi.model->parameter_count(), 19 + 36);
}

TEST(Models, ThreeLinkPendulumMatchesEquations95And96) {
  ModelInstance mi = Make({{"type", "pendulum_chain"}, {"links", 3}, {"actuated", {1, 2}}});
  Eigen::VectorXd p = mi.parameters;
  const double M1 = 0.02, M2 = 0.03, M3 = 0.04, l1 = 0.02, l2 = 0.03, l3 = 0.045, I1 = 0.0101, I2 = 0.0103,
               I3 = 0.0107, k1 = 0.011, k2 = 0.022, k3 = 0.033, g = 9.81;
  p.head(12) << M1, M2, M3, l1, l2, l3, I1, I2, I3, k1, k2, k3;
  Eigen::Matrix3d mm, dd;
  mm << I1 + l1 * l1 / 4 * M1 + l1 * l1 * (M2 + M3), M2 * l2 / 2 * l1 + M3 * l1 * l2, M3 * l3 / 2 * l1,
      M2 * l2 / 2 * l1 + M3 * l1 * l2, I2 + l2 * l2 / 4 * M2 + l2 * l2 * M3, M3 * l3 / 2 * l2,
      M3 * l3 / 2 * l1, M3 * l3 / 2 * l2, I3 + M3 * l3 * l3 / 4;
  dd << -M1 * g * l1 / 2 - (M2 + M3) * g * l1 - k1 - k2, k2, 0,
      k2, -M2 * g * l2 / 2 - M3 * g * l2 - k2 - k3, k3,
      0, k3, -M3 * g * l3 / 2 - k3;
  Eigen::MatrixXd k = Eigen::MatrixXd::Random(2, 6) * 0.1;
  for (int c = 0; c < 2; ++c)
    for (int j = 0; j < 6; ++j) p(12 + c * 6 + j) = k(c, j);
  Eigen::MatrixXd kfull = Eigen::MatrixXd::Zero(3, 6);
  kfull.topRows(2) = k;  // the third gain row is absent: under-actuation of the thesis' study
  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(6, 6);
  expected.topRightCorner(3, 3) = mm.inverse() * dd;
  expected.bottomLeftCorner(3, 3) = Eigen::Matrix3d::Identity();
  expected.topRows(3) -= mm.inverse() * kfull;  // eq. 99
  EXPECT_LT((mi.model->ClosedLoop(p) - expected).cwiseAbs().maxCoeff(), 1e-10);
}

TEST(Models, SinglePendulumMatchesEquation125) {
  ModelInstance mi = Make({{"type", "single_pendulum"}, {"parameters", {{"K1", 0.3}, {"K2", -0.2}}}});
  const Eigen::VectorXd p = mi.parameters;
  const double m = p(0), l = p(1), I = p(2), k = p(3), c = p(4);
  const Eigen::MatrixXd a = mi.model->ClosedLoop(p);
  EXPECT_NEAR(a(0, 0), -c / I - 0.3 / I, 1e-12);
  EXPECT_NEAR(a(0, 1), (-m * 9.81 * l - k) / I + 0.2 / I, 1e-12);
  EXPECT_EQ(a(1, 0), 1.0);
  EXPECT_EQ(a(1, 1), 0.0);
}

TEST(Models, KinematicRowsAndUnactuatedZerosAreFixedEntries) {
  ModelInstance mi = Make({{"type", "pendulum_chain"}, {"links", 3}, {"actuated", {1, 2}}});
  const auto free = mi.model->FreeEntries();
  for (int i = 3; i < 6; ++i)
    for (int j = 0; j < 6; ++j) EXPECT_FALSE(free(i, j)) << i << "," << j;
  // Dynamic rows: the mass matrix couples everything to the angle block; the velocity block
  // moves only through the gains of the actuated links (no dampers).
  for (int i = 0; i < 3; ++i)
    for (int j = 3; j < 6; ++j) EXPECT_TRUE(free(i, j));
}

TEST(Models, BadModelSpecsNameTheirField) {
  auto expect = [](const Json& j, const std::string& code, const std::string& path) {
    try {
      Make(j);
      FAIL() << "expected an error for " << j.dump();
    } catch (const JobError& e) {
      EXPECT_EQ(ToString(e.error().code), code) << e.what();
      EXPECT_EQ(e.error().path, path) << e.what();
    }
  };
  expect({{"type", "mass_chain"}, {"masses", 3}, {"actuated", {1, 4}}}, "invalid_spec", "/spec/model/actuated/1");
  expect({{"type", "mass_chain"}, {"masses", 3}, {"actuated", {1, 1}}}, "invalid_spec", "/spec/model/actuated/1");
  expect({{"type", "mass_chain"}, {"masses", 0}}, "invalid_spec", "/spec/model/masses");
  expect({{"type", "mass_chain"}, {"masses", 2}, {"parameters", {{"m7", 1.0}}}}, "invalid_spec", "/spec/model/parameters/m7");
  expect({{"type", "mass_chain"}, {"masses", 2}, {"parameters", {{"m1", -1.0}}}}, "invalid_spec", "/spec/model/parameters/m1");
  expect({{"type", "rocket"}}, "invalid_spec", "/spec/model/type");
  expect({{"type", "pendulum_chain"}, {"links", 2}, {"actuation", "hip"}}, "invalid_spec", "/spec/model/actuation");
  expect({{"type", "affine"}, {"a0", {{"rows", 2}, {"cols", 2}, {"data", {0, 1, 2, 3}}}}, {"free", {{3, 1}}}},
         "invalid_spec", "/spec/model/free/0");
  expect({{"type", "affine"},
          {"a0", {{"rows", 2}, {"cols", 2}, {"data", {0, 1, 2, 3}}}},
          {"equalities", {{{"terms", {{1, 2, 1.0}}}, {"rhs", 5.0}}}}},
         "inconsistent_constraints", "/spec/model/equalities/0");
  expect({{"type", "mass_chain"}, {"masses", 2}, {"gains", {{"rows", 1}, {"cols", 4}, {"data", {0, 0, 0, 0}}}}},
         "invalid_spec", "/spec/model/gains");
}

TEST(Models, FiftyLinkSnakeIsANormalInput) {
  ModelInstance mi = Make({{"type", "pendulum_chain"}, {"links", 50}, {"actuated", {1, 10, 20, 30, 40, 50}}});
  const Derivatives d = mi.model->Differentiate(mi.parameters);
  EXPECT_EQ(d.a.rows(), 100);
  EXPECT_EQ(d.jacobian.cols(), mi.model->parameter_count());
  EXPECT_TRUE(d.a.allFinite());
}

}  // namespace
}  // namespace modeshaper::models
