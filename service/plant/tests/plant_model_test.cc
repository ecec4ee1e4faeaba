#include <cmath>

#include <gtest/gtest.h>

#include "modeshaper/sim/lti.h"
#include "plant_model.h"

namespace modeshaper::plant {
namespace {

using Json = nlohmann::json;

Json ThreeLinkPendulum(const std::string& plant) {
  return {{"plant", plant},
          {"model",
           {{"type", "pendulum_chain"},
            {"links", 3},
            {"actuated", {1, 2, 3}},
            {"dampers", true},
            {"parameters", {{"K1", 0.002}, {"K5", -0.01}, {"K9", 0.004}, {"K14", 0.003}}}}},
          {"forcing", {{{"omega", 3.0}, {"amplitude", {0.001, 0.0, 0.0005}}, {"phase", {0.0, 0.0, 1.0}}}}}};
}

TEST(PlantDesign, LinearPlantMatchesTheEngineSimulationSampleForSample) {
  Json doc = {{"system",
               {{"a", {{"rows", 2}, {"cols", 2}, {"data", {0.0, 1.0, -4.0, -0.2}}}},
                {"b", {{"rows", 2}, {"cols", 1}, {"data", {0.0, 1.0}}}}}},
              {"forcing", {{{"omega", 1.5}, {"amplitude", {1.0}}, {"phase", {0.3}}}}},
              {"initial_state", {0.5, 0.0}}};
  const Design d = ReadDesign(doc);
  auto plant = MakePlant(d);
  const double rate = 100.0;
  const sim::LtiResponse ref = sim::SimulateLti(d.a, d.b, d.forcing, d.initial_state, 5.0, rate);
  for (Eigen::Index k = 1; k < ref.times.size(); ++k) {
    plant->Step(1.0 / rate);
    ASSERT_NEAR(plant->time(), ref.times(k), 1e-9);
    ASSERT_LT((plant->state() - ref.states.col(k)).norm(), 1e-9) << "sample " << k;
  }
  plant->Reset();
  EXPECT_EQ(plant->time(), 0.0);
  EXPECT_LT((plant->state() - d.initial_state).norm(), 1e-15);
}

TEST(PlantDesign, NonlinearPendulumLinearisesToTheDesignsClosedLoop) {
  Json doc = ThreeLinkPendulum("nonlinear");
  doc.erase("forcing");
  const Design d = ReadDesign(doc);
  const Eigen::Index n = d.a.rows();
  Eigen::MatrixXd jac(n, n);
  const double h = 1e-7;
  for (Eigen::Index j = 0; j < n; ++j) {
    Eigen::VectorXd zp = Eigen::VectorXd::Zero(n), zm = Eigen::VectorXd::Zero(n);
    zp(j) = h;
    zm(j) = -h;
    jac.col(j) = (PendulumRhs(d, 0.0, zp) - PendulumRhs(d, 0.0, zm)) / (2 * h);
  }
  EXPECT_LT((jac - d.a).norm(), 1e-5 * std::max(1.0, d.a.norm())) << "jacobian\n" << jac << "\nA~\n" << d.a;
}

TEST(PlantDesign, NonlinearPendulumFollowsTheLinearModelAtSmallAmplitude) {
  const Design lin = ReadDesign(ThreeLinkPendulum("linear"));
  const Design nl = ReadDesign(ThreeLinkPendulum("nonlinear"));
  auto a = MakePlant(lin), b = MakePlant(nl);
  EXPECT_STREQ(b->name(), "nonlinear");
  double peak = 0, gap = 0;
  for (int k = 0; k < 2000; ++k) {
    a->Step(0.001);
    b->Step(0.001);
    peak = std::max(peak, a->state().cwiseAbs().maxCoeff());
    gap = std::max(gap, (a->state() - b->state()).cwiseAbs().maxCoeff());
  }
  ASSERT_GT(peak, 1e-6);
  EXPECT_LT(gap, 1e-3 * peak + 1e-12) << "peak " << peak;
}

TEST(PlantDesign, BadDesignsNameTheirField) {
  auto message = [](const Json& doc) {
    try {
      ReadDesign(doc);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message(Json::array()).find("JSON object"), std::string::npos);
  EXPECT_NE(message(Json::object()).find("give 'system', 'model'"), std::string::npos);
  EXPECT_EQ(message({{"plant", "quantum"}, {"system", {}}}).rfind("/plant", 0), 0u);
  Json sys = {{"system", {{"a", {{"rows", 2}, {"cols", 2}, {"data", {1.0, 2.0, 3.0}}}}}}};
  EXPECT_EQ(message(sys).rfind("/system/a/data", 0), 0u);
  Json nonlinear_lti = {{"plant", "nonlinear"}, {"system", {{"a", {{"rows", 1}, {"cols", 1}, {"data", {-1.0}}}}}}};
  EXPECT_NE(message(nonlinear_lti).find("pendulum_chain"), std::string::npos);
  Json bad_model = ThreeLinkPendulum("linear");
  bad_model["model"]["links"] = 0;
  EXPECT_EQ(message(bad_model).rfind("/model/links", 0), 0u) << message(bad_model);
  Json bad_forcing = ThreeLinkPendulum("linear");
  bad_forcing["forcing"][0]["amplitude"] = {1.0};
  EXPECT_EQ(message(bad_forcing).rfind("/forcing/0/amplitude", 0), 0u);
}

}  // namespace
}  // namespace modeshaper::plant
